//! The closed-loop co-simulation master of the Lorentz formation FMUs, through the `fmi` crate's
//! FMI 2.0 / 3.0 importers: scenarios as data, Monte Carlo dispersions, the co-simulation loop,
//! online metrics, streamed output (CSV, CCSDS OEM) and plots. Not linked into the FMUs.

pub mod checkout;
pub mod cosim;
pub mod dispersions;
pub mod metrics;
pub mod oem;
pub mod output;
pub mod plot;
pub mod scenario;

/// The last error an FMU or the importer logged (see [`log_to_stderr`]), for the message of a
/// failed run.
pub fn last_logged_error() -> Option<String> {
    LAST_ERROR.lock().ok().and_then(|e| e.clone())
}

static LAST_ERROR: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Sends the FMUs' and the importer's warnings and errors to stderr, and keeps the last error.
pub fn log_to_stderr() {
    struct StderrLog;
    impl log::Log for StderrLog {
        fn enabled(&self, m: &log::Metadata) -> bool {
            m.level() <= log::Level::Warn
        }
        fn log(&self, r: &log::Record) {
            if self.enabled(r.metadata()) {
                eprintln!("[{} {}] {}", r.level(), r.target(), r.args());
                if r.level() == log::Level::Error
                    && let Ok(mut last) = LAST_ERROR.lock()
                {
                    *last = Some(format!("{}", r.args()));
                }
            }
        }
        fn flush(&self) {}
    }
    static LOG: StderrLog = StderrLog;
    if log::set_logger(&LOG).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
}
