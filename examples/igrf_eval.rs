//! IGRF-14 field on the command line, for the Python cross-check (`tests/python/test_igrf.py`).
//!
//! Reads lines `year r_m colat_rad lon_rad` on stdin (decimal year, geocentric radius [m],
//! geocentric colatitude and east longitude [rad]) and prints, for each, `B_r B_theta B_phi` in
//! nT with 17 significant digits (B_r up, B_theta south, B_phi east), or `ERR <message>` when the
//! evaluation is refused. `cargo run --release --example igrf_eval [-- DEGREE]` (default 13).

use lorentz_formation::astro::igrf;
use std::io::{self, BufRead, BufWriter, Write};

fn main() -> io::Result<()> {
    let degree: usize = match std::env::args().nth(1) {
        None => igrf::MAX_DEGREE,
        Some(a) => a.parse().unwrap_or_else(|_| {
            eprintln!("usage: igrf_eval [DEGREE]  (stdin: year r_m colat_rad lon_rad)");
            std::process::exit(2)
        }),
    };
    let stdin = io::stdin();
    let mut out = BufWriter::new(io::stdout().lock());
    for line in stdin.lock().lines() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = match line.split_whitespace().map(str::parse::<f64>).collect::<Result<Vec<_>, _>>()
        {
            Ok(v) if v.len() == 4 => v,
            _ => {
                writeln!(out, "ERR expected four numbers: year r_m colat_rad lon_rad, got {line:?}")?;
                continue;
            }
        };
        match igrf::field_spherical(v[0], degree, v[1], v[2], v[3]) {
            Ok(b) => writeln!(out, "{:.16e} {:.16e} {:.16e}", b.b_r * 1e9, b.b_theta * 1e9, b.b_phi * 1e9)?,
            Err(e) => writeln!(out, "ERR {e}")?,
        }
    }
    out.flush()
}
