//! The f06 `D I S P L A C E M E N T   V E C T O R` table, written in Nastran's own
//! layout (`I14, A7, 6(1X, E13.6, 1X)`, 50 rows a page) so that scripts that parse
//! Nastran output (pyNastran's f06 reader among them) read it unchanged.

use std::io::{self, Write};

/// One row: grid id and six components (T1 T2 T3 R1 R2 R3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplacementRow {
    pub grid: u64,
    pub values: [f64; 6],
}

const ROWS_PER_PAGE: usize = 50;

/// Write the table for one subcase.
pub fn write_displacement_vector(
    out: &mut dyn Write,
    title: &str,
    subcase: u32,
    rows: &[DisplacementRow],
) -> io::Result<()> {
    let pages = rows.len().div_ceil(ROWS_PER_PAGE).max(1);
    for page in 0..pages {
        writeln!(out, "1    {title:<72} MESHMORPH   PAGE {:>5}", page + 1)?;
        writeln!(out, "     ")?;
        writeln!(out, "0{:>115}", format!("SUBCASE {subcase}"))?;
        writeln!(out, " ")?;
        writeln!(out, "{:45}D I S P L A C E M E N T   V E C T O R", "")?;
        writeln!(out, " ")?;
        writeln!(out, "      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3")?;
        let end = ((page + 1) * ROWS_PER_PAGE).min(rows.len());
        for row in &rows[page * ROWS_PER_PAGE..end] {
            let mut line = format!("{:>14}{:>7}     ", row.grid, "G");
            for v in row.values {
                line.push_str(&format_e13(v));
                line.push_str("  ");
            }
            writeln!(out, "{}", line.trim_end())?;
        }
    }
    Ok(())
}

/// FORTRAN `E13.6` with Nastran's habit of printing exact zeros as `0.0`.
fn format_e13(v: f64) -> String {
    if v == 0.0 {
        return format!("{:<13}", " 0.0");
    }
    let s = format!("{:.6E}", v.abs());
    let (m, e) = s.split_once('E').unwrap_or((&s, "0"));
    let e: i32 = e.parse().unwrap_or(0);
    let sign = if v < 0.0 { '-' } else { ' ' };
    format!("{sign}{m}E{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_match_nastran_columns() {
        let mut out = Vec::new();
        let rows = [
            DisplacementRow {
                grid: 2,
                values: [6.224124e-06, 2.957988e-06, 0.0, 0.0, 0.0, 6.779606e-07],
            },
            DisplacementRow {
                grid: 1,
                values: [0.0; 6],
            },
        ];
        write_displacement_vector(&mut out, "T", 1, &rows).expect("write");
        let text = String::from_utf8(out).expect("utf8");
        // These two lines are copied from an MSC Nastran f06 (plate.f06 in the corpus).
        assert!(text.contains("             2      G      6.224124E-06   2.957988E-06   0.0            0.0            0.0            6.779606E-07\n"));
        assert!(text.contains("             1      G      0.0            0.0            0.0            0.0            0.0            0.0\n"));
    }
}
