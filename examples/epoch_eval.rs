//! Start epoch, Earth rotation angle and decimal year on the command line, for the Python
//! cross-check against ERFA (`tests/python/test_epoch.py`).
//!
//! Reads lines `t_seconds EPOCH` on stdin (EPOCH: the rest of the line, ISO 8601 or
//! `JD <number>`, as `StartEpoch::parse`) and prints, for each, `jd_utc era_rad decimal_year` at
//! start + t with 17 significant digits, or `ERR <message>`.

use lorentz_formation::astro::epoch::StartEpoch;
use std::io::{self, BufRead, BufWriter, Write};

fn main() -> io::Result<()> {
    let stdin = io::stdin();
    let mut out = BufWriter::new(io::stdout().lock());
    for line in stdin.lock().lines() {
        let line = line?;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let (t, text) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
        let Ok(t) = t.parse::<f64>() else {
            writeln!(out, "ERR expected: t_seconds EPOCH, got {line:?}")?;
            continue;
        };
        match StartEpoch::parse(text) {
            Ok(e) => writeln!(
                out,
                "{:.16e} {:.16e} {:.16e}",
                e.julian_date_utc(t),
                e.earth_rotation_angle(t),
                e.decimal_year(t)
            )?,
            Err(e) => writeln!(out, "ERR {e}")?,
        }
    }
    out.flush()
}
