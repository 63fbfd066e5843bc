//! The table on stdout and the files of `deform validate` (`validation.md`,
//! `validation.json`, the SVG plots).

use std::fmt::Write as _;
use std::path::Path;

use super::{plot, Report};

/// The table as Markdown (also printed on stdout).
pub fn table(r: &Report) -> String {
    let mut s = String::new();
    s.push_str("| case | solver | variant | resolution | error measure | error | tolerance | wall time (s) | pass |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    // A `|` inside a cell would end it: escape it.
    let cell = |text: &str| text.replace('|', "\\|");
    for c in &r.results {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.3e} | {} | {:.2} | {} |",
            cell(&c.case),
            cell(&c.solver),
            cell(&c.variant),
            cell(&c.resolution),
            cell(&c.measure),
            c.error,
            cell(&c.tolerance),
            c.wall_s,
            if c.pass { "pass" } else { "**FAIL**" }
        );
    }
    s
}

/// Writes `validation.md`, `validation.json` and the plots into `dir`.
pub fn write(
    r: &Report,
    dir: &Path,
    command: &str,
    total_wall_s: f64,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    std::fs::create_dir_all(dir)?;
    for p in &r.plots {
        plot::write_svg(p, &dir.join(&p.file))?;
    }
    let passed = r.results.iter().filter(|c| c.pass).count();
    let mut md = String::new();
    let _ = writeln!(md, "# deform validate\n");
    let _ = writeln!(
        md,
        "Command: `{command}`; {passed}/{} rows pass; total wall time {total_wall_s:.1} s.\n",
        r.results.len()
    );
    md.push_str(&table(r));
    if !r.notes.is_empty() {
        md.push_str("\n## Notes\n\n");
        for n in &r.notes {
            let _ = writeln!(md, "- {n}");
        }
    }
    if !r.plots.is_empty() {
        md.push_str("\n## Plots\n\n");
        for p in &r.plots {
            let _ = writeln!(md, "![{}]({})\n", p.title, p.file);
        }
    }
    std::fs::write(dir.join("validation.md"), md)?;
    let json = serde_json::json!({
        "command": command,
        "total_wall_s": total_wall_s,
        "passed": passed,
        "rows": r.results.len(),
        "results": r.results,
        "notes": r.notes,
        "plots": r.plots.iter().map(|p| p.file.clone()).collect::<Vec<_>>(),
    });
    std::fs::write(
        dir.join("validation.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_bar_inside_a_cell_does_not_split_the_row() {
        let mut r = super::Report::default();
        r.results.push(super::super::CaseResult::info(
            "case",
            "mpm",
            "v",
            "res",
            "|x − 1|",
            0.5,
            1.0,
        ));
        let t = super::table(&r);
        let row = t.lines().nth(2).expect("a row");
        // Nine cells: ten unescaped bars.
        let bars = row.replace("\\|", "").matches('|').count();
        assert_eq!(bars, 10, "{row}");
        assert!(row.contains("\\|x − 1\\|"), "{row}");
    }
}
