//! Converts the SCAMPI measurements (`../shared/data/measured/scampi/scampi_real_1000.csv`,
//! read from where it lies, never copied) into the CSV `cdpr-wfw fit` reads:
//! `x,y,z,roll,pitch,yaw,time,l1..l4`. The tracker's quaternion (w first) becomes roll,
//! pitch, yaw with `R = Rz(yaw) Ry(pitch) Rx(roll)`. The per-sample pulley positions are
//! not written: `configs/scampi.toml` holds their means, which this prints.
//!
//! Usage: `cargo run --example scampi_to_csv -- OUT.csv [SCAMPI_DIR]`. Where the data
//! folder is absent it says so and exits successfully without writing anything.

use std::path::{Path, PathBuf};

/// The data folder, relative to the repository root.
pub const SCAMPI_DIR: &str = "../shared/data/measured/scampi";

/// Roll, pitch, yaw of a unit quaternion `(w, x, y, z)` for `R = Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn quaternion_to_rpy(w: f64, x: f64, y: f64, z: f64) -> [f64; 3] {
    let n = (w * w + x * x + y * y + z * z).sqrt();
    let (w, x, y, z) = (w / n, x / n, y / n, z / n);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

/// The converted CSV text and the mean pulley positions (m).
pub type Converted = (String, [[f64; 3]; 4]);

/// The converted CSV text and the mean pulley positions, from the data set's CSV text.
pub fn convert(text: &str) -> Result<Converted, String> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or("empty file")?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("column `{name}` missing"))
    };
    let names = [
        "t_s", "x_m", "y_m", "z_m", "qw", "qx", "qy", "qz", "l1_m", "l2_m", "l3_m", "l4_m",
    ];
    let idx: Vec<usize> = names.iter().map(|n| col(n)).collect::<Result<_, _>>()?;
    let mut pidx = Vec::new();
    for i in 1..=4 {
        for a in ["x", "y", "z"] {
            pidx.push(col(&format!("pulley{i}_{a}_m"))?);
        }
    }
    let mut out = String::from("x,y,z,roll,pitch,yaw,time,l1,l2,l3,l4\n");
    let mut sum = [[0.0; 3]; 4];
    let mut count = 0usize;
    for (k, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<f64> = line
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("line {}: {e}", k + 2))?;
        let v = |j: usize| f[idx[j]];
        let rpy = quaternion_to_rpy(v(4), v(5), v(6), v(7));
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            v(1),
            v(2),
            v(3),
            rpy[0],
            rpy[1],
            rpy[2],
            v(0),
            v(8),
            v(9),
            v(10),
            v(11)
        ));
        for (i, s) in sum.iter_mut().enumerate() {
            for (a, s) in s.iter_mut().enumerate() {
                *s += f[pidx[3 * i + a]];
            }
        }
        count += 1;
    }
    let n = count.max(1) as f64;
    Ok((out, sum.map(|p| p.map(|s| s / n))))
}

/// Reads the data set from `dir`; `Ok(None)` when it is absent.
pub fn convert_dir(dir: &Path) -> Result<Option<Converted>, String> {
    let path = dir.join("scampi_real_1000.csv");
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    convert(&text)
        .map(Some)
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[allow(dead_code)]
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(out) = args.get(1) else {
        eprintln!("usage: scampi_to_csv OUT.csv [SCAMPI_DIR (default {SCAMPI_DIR})]");
        std::process::exit(2);
    };
    let dir = args
        .get(2)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(SCAMPI_DIR));
    match convert_dir(&dir) {
        Ok(None) => {
            // NB: exit 2, not 0: a script that goes on to fit OUT.csv would otherwise
            // fail later, or fit an old file.
            eprintln!(
                "{} not found: the SCAMPI data is not here, nothing converted (give the folder as the second argument)",
                dir.display()
            );
            std::process::exit(2);
        }
        Ok(Some((csv, pulleys))) => {
            // Written to a temporary file and renamed: never half a file at OUT.
            let tmp = format!("{out}.tmp");
            if let Err(e) = std::fs::write(&tmp, csv).and_then(|()| std::fs::rename(&tmp, out)) {
                let _ = std::fs::remove_file(&tmp);
                eprintln!("cannot write {out}: {e}");
                std::process::exit(2);
            }
            eprintln!("wrote {out}; mean pulley positions (m):");
            for (i, p) in pulleys.iter().enumerate() {
                eprintln!("  {}: [{:.5}, {:.5}, {:.5}]", i + 1, p[0], p[1], p[2]);
            }
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    }
}
