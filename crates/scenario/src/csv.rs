//! CSV replay of an obstacle's motion: `[[obstacle]] csv = "FILE"`.
//!
//! The file (path relative to the experiment or scenario file) has a header
//! line naming its columns — `t`, `x`, `y` and optionally `radius`, in any
//! order, no others — then one row per sample: time t (s, run time, ≥ 0,
//! strictly increasing), position x, y (m, base frame) and the radius (m,
//! ≥ 0). Blank lines and lines starting with `#` are skipped. Between rows the
//! obstacle moves linearly; before the first row it sits at the first row's
//! position, after the last it holds the last row.
//!
//! An obstacle has one radius for the whole run (the planner, the plant and
//! the pre-checks use one value), so a `radius` column must hold the same
//! value on every row; it replaces the obstacle's `radius` key, which must
//! then be absent. Without a `radius` column the `radius` key (default 0)
//! applies.
//!
//! The rows become an ordinary [`MovingObstacle`] (piecewise-linear path, held
//! after the last point), so every consumer — planner, plant, obstacle
//! service, `horizon solve` — replays exactly the same motion. Every problem
//! is a [`LoadError::Invalid`] for the key `obstacle[i].csv` of the experiment
//! file whose message names the CSV file, the line (1-based) and what was
//! expected, e.g.
//!
//! ```text
//! exp.toml: obstacle[0].csv: crossing.csv line 4: expected t strictly increasing, got t = 0.5 after t = 0.5
//! ```
//!
//! Limits ([`crate::limits`]): a regular file of at most
//! [`crate::limits::MAX_CSV_BYTES`] (64 MiB), at most [`MAX_ROWS`] rows,
//! times t <= [`crate::limits::MAX_TIME_S`], |x|, |y| <=
//! [`crate::limits::MAX_POSITION_M`], radius <= [`crate::limits::MAX_OBSTACLE_SIZE_M`].

use std::path::Path;

use horizon_arm::Point;

use crate::error::{clip, LoadError};
use crate::limits::{num, MAX_CSV_BYTES, MAX_OBSTACLE_SIZE_M, MAX_POSITION_M, MAX_TIME_S};
use crate::task::MovingObstacle;

/// Most rows a CSV obstacle may have (a 10-minute run at 1 kHz;
/// [`crate::limits::MAX_WAYPOINTS`]).
pub const MAX_ROWS: usize = crate::limits::MAX_WAYPOINTS;

/// Reads the CSV `csv` (relative to `file`'s directory) into an obstacle.
/// `key` is the experiment key (`obstacle[i].csv`), `radius` the obstacle's
/// `radius` key if given.
pub fn load_obstacle(file: &Path, key: &str, csv: &str, radius: Option<f64>) -> Result<MovingObstacle, LoadError> {
    let err = |m: String| Err(LoadError::invalid(file, key, m));
    if csv.trim().is_empty() {
        return err("expected a path to a CSV file (relative to this file), got an empty string".into());
    }
    let path = file.parent().unwrap_or_else(|| Path::new("")).join(csv);
    let shown = clip(&path.display().to_string(), 300).into_owned();
    let text = match crate::input::read_text(&path, MAX_CSV_BYTES) {
        Ok(t) => t,
        Err(e) => {
            return err(format!(
                "expected a readable CSV file of t, x, y[, radius] rows, but {shown} cannot be read: {e}"
            ))
        }
    };
    let (rows, col_radius) = match parse(&text) {
        Ok(p) => p,
        Err((line, m)) => return err(format!("{shown} line {line}: {m}")),
    };
    let radius = match (col_radius, radius) {
        (Some(_), Some(_)) => {
            return err(format!(
                "{shown}: expected the radius either in a `radius` column or in the obstacle's `radius` key, not both"
            ))
        }
        (Some(r), None) | (None, Some(r)) => r,
        (None, None) => 0.0,
    };
    Ok(MovingObstacle { at: rows[0].1, radius, path: rows })
}

/// Parses the CSV text: rows (t, position) and the radius column's value if
/// there is one. Errors are (1-based line, message).
#[allow(clippy::type_complexity)]
fn parse(text: &str) -> Result<(Vec<(f64, Point)>, Option<f64>), (usize, String)> {
    let mut lines =
        text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hline, header)) = lines.next() else {
        return Err((1, "expected a header line `t,x,y` or `t,x,y,radius`, got an empty file".into()));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| names.iter().position(|c| *c == name);
    let bad_header = || {
        Err((
            hline,
            format!(
                "expected a header line naming the columns t, x, y and optionally radius (e.g. `t,x,y`), got `{}`",
                clip(header, 80)
            ),
        ))
    };
    let (Some(ct), Some(cx), Some(cy)) = (col("t"), col("x"), col("y")) else { return bad_header() };
    let cr = col("radius");
    let known = 3 + cr.is_some() as usize;
    if names.len() != known || names.iter().any(|c| !["t", "x", "y", "radius"].contains(c)) {
        return bad_header();
    }
    let mut rows: Vec<(f64, Point)> = Vec::new();
    let mut radius: Option<(usize, f64)> = None;
    for (line, l) in lines {
        let cells: Vec<&str> = l.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err((
                line,
                format!(
                    "expected {} comma-separated numbers ({}), got {} fields",
                    names.len(),
                    clip(header, 80),
                    cells.len()
                ),
            ));
        }
        let cell = |c: usize| -> Result<f64, (usize, String)> {
            match cells[c].parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err((
                    line,
                    format!("expected a finite number in column `{}`, got `{}`", names[c], clip(cells[c], 40)),
                )),
            }
        };
        let (t, x, y) = (cell(ct)?, cell(cx)?, cell(cy)?);
        if t < 0.0 {
            return Err((line, format!("expected a time t >= 0, got t = {}", num(t))));
        }
        if t > MAX_TIME_S {
            return Err((line, format!("expected a time t <= {} s, got t = {}", num(MAX_TIME_S), num(t))));
        }
        if x.abs() > MAX_POSITION_M || y.abs() > MAX_POSITION_M {
            return Err((
                line,
                format!(
                    "expected a position x, y within ±{} m, got x = {}, y = {}",
                    num(MAX_POSITION_M),
                    num(x),
                    num(y)
                ),
            ));
        }
        if let Some(&(tp, _)) = rows.last() {
            if t <= tp {
                return Err((
                    line,
                    format!("expected t strictly increasing, got t = {} after t = {}", num(t), num(tp)),
                ));
            }
        }
        if let Some(c) = cr {
            let r = cell(c)?;
            if !(0.0..=MAX_OBSTACLE_SIZE_M).contains(&r) {
                return Err((
                    line,
                    format!("expected a radius >= 0 and <= {} m, got {}", num(MAX_OBSTACLE_SIZE_M), num(r)),
                ));
            }
            match radius {
                None => radius = Some((line, r)),
                Some((l0, r0)) if r0 != r => {
                    return Err((
                        line,
                        format!(
                            "expected the same radius on every row (an obstacle has one radius), got {} here and {} on line {l0}",
                            num(r),
                            num(r0)
                        ),
                    ))
                }
                _ => {}
            }
        }
        if rows.len() >= MAX_ROWS {
            return Err((line, format!("expected at most {MAX_ROWS} rows")));
        }
        rows.push((t, Point::new(x, y)));
    }
    if rows.is_empty() {
        return Err((hline, "expected at least one row of numbers after the header, got none".into()));
    }
    Ok((rows, radius.map(|(_, r)| r)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_in_any_column_order_with_comments() {
        let (rows, r) = parse("# a comment\ny, t ,x,radius\n\n0.1,0,0.5,0.02\n0.2,1.5,0.6,0.02\n").unwrap();
        assert_eq!(rows, vec![(0.0, Point::new(0.5, 0.1)), (1.5, Point::new(0.6, 0.2))]);
        assert_eq!(r, Some(0.02));
        assert_eq!(parse("t,x,y\n0,1,2\n").unwrap().1, None);
    }

    #[test]
    fn refuses_bad_rows_with_their_line() {
        let e = |t: &str| parse(t).unwrap_err();
        assert_eq!(e("").0, 1);
        assert_eq!(e("t,x\n0,1\n").0, 1);
        assert_eq!(e("t,x,y,z\n0,1,2,3\n").0, 1);
        assert_eq!(e("t,x,y\n").0, 1);
        assert_eq!(e("t,x,y\n0,1\n").0, 2);
        assert_eq!(e("t,x,y\n0,1,nan\n").0, 2);
        assert_eq!(e("t,x,y\n-1,1,2\n").0, 2);
        assert_eq!(e("t,x,y\n0,1,2\n# c\n0,1,2\n").0, 4);
        assert_eq!(e("t,x,y,radius\n0,1,2,0.1\n1,1,2,0.2\n").0, 3);
        assert_eq!(e("t,x,y,radius\n0,1,2,-0.1\n").0, 2);
    }
}
