//! Streamed output of a run: rows are written as the master produces them, thinned to one every
//! `every` seconds (plus the horizon), so a run's memory does not grow with its length.
//! Numbers are written with `ryu` (shortest text that reads back to the same f64).

use crate::cosim::Row;
use std::io::Write;

/// The columns of `trajectory.csv` (the ECI ones only with `eci`).
pub fn header(eci: bool) -> String {
    let mut h =
        "t,rho_x,rho_y,rho_z,rhodot_x,rhodot_y,rhodot_z,e_x,e_y,e_z,e_vx,e_vy,e_vz,q_m,f_ct".to_string();
    if eci {
        for b in ["r_c", "v_c", "r_d", "v_d"] {
            for a in ["x", "y", "z"] {
                h.push_str(&format!(",{b}_{a}"));
            }
        }
    }
    h
}

/// Which rows a decimated output keeps: the first, then the first row at or after each multiple
/// of `every` [s], and the last (the horizon). `every = 0` keeps every row.
#[derive(Clone, Debug)]
pub struct Decimation {
    every: f64,
    next: f64,
    stop: f64,
    eps: f64,
}

impl Decimation {
    /// Rows every `every` seconds of a run ending at `stop`.
    pub fn new(every: f64, stop: f64) -> Result<Decimation, String> {
        if !(every >= 0.0 && every.is_finite()) {
            return Err(format!("--output-every {every}: a non-negative number of seconds"));
        }
        Ok(Decimation { every, next: 0.0, stop, eps: 1e-9 * stop.max(1.0) })
    }

    /// Whether the row at `t` is kept (call once per row, times increasing).
    pub fn keep(&mut self, t: f64) -> bool {
        if self.every == 0.0 || t >= self.stop - self.eps {
            return true;
        }
        if t >= self.next - self.eps {
            // The next multiple of `every` strictly after t.
            self.next = ((t + self.eps) / self.every).floor() * self.every + self.every;
            return true;
        }
        false
    }
}

/// `trajectory.csv`, one line per kept row.
pub struct TrajectoryCsv<W: Write> {
    w: W,
    eci: bool,
    buf: ryu::Buffer,
    line: String,
}

impl<W: Write> TrajectoryCsv<W> {
    /// Writes the header.
    pub fn new(mut w: W, eci: bool) -> std::io::Result<Self> {
        writeln!(w, "{}", header(eci))?;
        Ok(TrajectoryCsv { w, eci, buf: ryu::Buffer::new(), line: String::with_capacity(512) })
    }

    /// Writes one row.
    pub fn row(&mut self, r: &Row) -> std::io::Result<()> {
        let s = &r.sample;
        self.line.clear();
        let mut push = |line: &mut String, v: f64| {
            line.push_str(self.buf.format(v));
        };
        push(&mut self.line, s.t);
        for v in r.hill.iter().chain(s.e.iter()).chain([s.q_m, s.f_ct].iter()) {
            self.line.push(',');
            push(&mut self.line, *v);
        }
        if self.eci {
            for v in &r.eci {
                self.line.push(',');
                push(&mut self.line, *v);
            }
        }
        self.line.push('\n');
        self.w.write_all(self.line.as_bytes())
    }

    /// Flushes the writer.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_multiples_and_the_horizon() {
        let mut d = Decimation::new(1.0, 2.35).unwrap();
        let kept: Vec<f64> = (0..=47).map(|k| k as f64 * 0.05).filter(|&t| d.keep(t)).collect();
        // 0, then the first rows at or after 1 and 2, and the horizon.
        assert_eq!(kept.len(), 4, "{kept:?}");
        assert!(
            (kept[1] - 1.0).abs() < 1e-12 && (kept[2] - 2.0).abs() < 1e-12 && (kept[3] - 2.35).abs() < 1e-12
        );
        let mut all = Decimation::new(0.0, 1.0).unwrap();
        assert!((0..10).all(|k| all.keep(k as f64 * 0.1)));
        assert!(Decimation::new(-1.0, 1.0).is_err() && Decimation::new(f64::NAN, 1.0).is_err());
    }

    #[test]
    fn rows_read_back_exactly() {
        let mut r = Row::default();
        r.sample.t = 0.1 + 0.2;
        r.sample.q_m = -1.234_567_890_123_456_7e-3;
        r.hill[2] = 1.0 / 3.0;
        r.eci[11] = 7_123.456_789_012_345;
        let mut w = TrajectoryCsv::new(Vec::new(), true).unwrap();
        w.row(&r).unwrap();
        let text = String::from_utf8(w.w.clone()).unwrap();
        let line: Vec<f64> = text.lines().nth(1).unwrap().split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(line.len(), header(true).split(',').count());
        assert_eq!((line[0], line[3], line[13], line[26]), (r.sample.t, r.hill[2], r.sample.q_m, r.eci[11]));
    }
}
