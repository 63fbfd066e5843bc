/// An error of the command line: bad input (exit 2) or a failed run (exit 1).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The user's input is wrong: arguments, scene file, parameters. Exit code 2.
    #[error("{0}")]
    Input(Box<dyn std::error::Error + Send + Sync>),
    /// A run started but could not finish (instability, interruption, I/O). Exit code 1.
    #[error("{0}")]
    Run(Box<dyn std::error::Error + Send + Sync>),
}

impl CliError {
    /// Bad input from any error or message.
    pub fn input(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        CliError::Input(e.into())
    }

    /// A failed run from any error or message.
    pub fn run(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        CliError::Run(e.into())
    }

    /// Process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Run(_) => 1,
        }
    }

    /// `error: message: cause: cause…`, one line.
    pub fn report(&self) -> String {
        let inner: &(dyn std::error::Error + 'static) = match self {
            CliError::Input(e) | CliError::Run(e) => e.as_ref(),
        };
        let mut s = format!("error: {inner}");
        let mut cur = inner.source();
        while let Some(c) = cur {
            s.push_str(&format!(": {c}"));
            cur = c.source();
        }
        s
    }
}
