//! One file per subcommand.

pub mod bench;
pub mod bench_scene;
pub mod check;
pub mod curves;
pub mod fit;
pub mod fit_scene;
pub mod materials;
pub mod render;
pub mod run;
pub mod validate;

/// The worker threads of a run: `requested` (`--threads` or the scene's), else every
/// core; 0 is an input error. Returns the count and the pool.
pub(crate) fn worker_pool(
    requested: Option<usize>,
) -> Result<(usize, rayon::ThreadPool), crate::CliError> {
    let threads = match requested {
        Some(0) => return Err(crate::CliError::input("--threads must be at least 1")),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::CliError::run(format!("cannot start {threads} worker threads: {e}")))?;
    Ok((threads, pool))
}
