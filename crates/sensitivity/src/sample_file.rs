//! Imported sample files, one column per factor, one row per point, as SALib writes them
//! (`salib sample ... -o FILE`: numbers separated by spaces, no header) or as a spreadsheet
//! does (comma- or tab-separated, optionally with a header row naming the factors).
//!
//! Rules: blank lines and lines starting with `#` are skipped; the first other line decides the
//! separator (a comma if it has one, otherwise any run of spaces and tabs); it is a header
//! exactly when every field is a factor's name, and then columns are matched by name (every
//! factor once, no other column); without a header the columns are the factors in order. A
//! value must be admitted by its factor (within a range, or one of a discrete factor's values).
//! Every error names the file, the line and, where it is one value, the column and factor.

use crate::SensitivityError;
use crate::space::{Factor, Value};

fn err(file: &str, line: usize, column: Option<usize>, message: String) -> SensitivityError {
    SensitivityError::SampleFile {
        file: file.to_owned(),
        line,
        column,
        message,
    }
}

/// Parse the text of a sample file named `file` (for messages) against `factors`; the points'
/// values in factor order, in each factor's own spelling.
pub fn parse_sample_file(
    text: &str,
    file: &str,
    factors: &[Factor],
) -> Result<Vec<Vec<Value>>, SensitivityError> {
    let mut comma: Option<bool> = None;
    let mut columns: Option<Vec<usize>> = None; // file column -> factor index
    let mut points = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let t = raw.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let comma = *comma.get_or_insert(t.contains(','));
        let fields: Vec<&str> = if comma {
            t.split(',').map(str::trim).collect()
        } else {
            t.split_whitespace().collect()
        };
        if columns.is_none() {
            let names: Vec<Option<usize>> = fields
                .iter()
                .map(|f| factors.iter().position(|x| x.name == *f))
                .collect();
            if names.iter().all(Option::is_some) {
                let idx: Vec<usize> = names.into_iter().map(|x| x.expect("all some")).collect();
                for (c, &i) in idx.iter().enumerate() {
                    if idx[..c].contains(&i) {
                        return Err(err(
                            file,
                            line,
                            Some(c + 1),
                            format!("header names `{}` twice", factors[i].name),
                        ));
                    }
                }
                if let Some(missing) = (0..factors.len()).find(|i| !idx.contains(i)) {
                    return Err(err(
                        file,
                        line,
                        None,
                        format!(
                            "header has no column `{}` (the factors are {})",
                            factors[missing].name,
                            names_of(factors)
                        ),
                    ));
                }
                columns = Some(idx);
                continue;
            }
            columns = Some((0..factors.len()).collect());
        }
        let cols = columns.as_ref().expect("set above");
        if fields.len() != cols.len() {
            return Err(err(
                file,
                line,
                None,
                format!(
                    "{} values, expected {} (one per factor: {})",
                    fields.len(),
                    cols.len(),
                    names_of(factors)
                ),
            ));
        }
        let mut row = vec![Value::Num(0.0); factors.len()];
        for (c, (field, &i)) in fields.iter().zip(cols).enumerate() {
            let f = &factors[i];
            if field.is_empty() {
                return Err(err(
                    file,
                    line,
                    Some(c + 1),
                    format!("empty value for `{}`", f.name),
                ));
            }
            let v = match field.parse::<f64>() {
                Ok(x) => Value::Num(x),
                Err(_) => Value::Text((*field).to_owned()),
            };
            row[i] = f.canonical(&v).ok_or_else(|| {
                err(
                    file,
                    line,
                    Some(c + 1),
                    format!("`{field}` for `{}`: expected {}", f.name, f.allowed()),
                )
            })?;
        }
        points.push(row);
    }
    if points.is_empty() {
        return Err(err(
            file,
            text.lines().count().max(1),
            None,
            "no sample rows".into(),
        ));
    }
    Ok(points)
}

fn names_of(factors: &[Factor]) -> String {
    factors
        .iter()
        .map(|f| f.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn factors() -> Vec<Factor> {
        vec![
            Factor::linear("a", 0.0, 1.0),
            Factor::log("b", 1.0, 100.0),
            Factor::discrete("c", vec!["tie", "replay"]),
        ]
    }

    fn msg(text: &str) -> String {
        parse_sample_file(text, "s.txt", &factors())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn salib_and_csv_files_read() {
        // SALib's `np.savetxt` form: space-separated, exponent notation, no header.
        let p = parse_sample_file(
            "5.000000e-01 1.000000e+01 tie\n\n# a comment\n2.5e-01 1e2 replay\n",
            "s.txt",
            &factors(),
        )
        .unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0][0], Value::Num(0.5));
        assert_eq!(p[1][1], Value::Num(100.0));
        assert_eq!(p[1][2], Value::Text("replay".into()));
        // A header in another order maps the columns by name.
        let q = parse_sample_file("c, b, a\ntie, 10, 0.5\n", "s.csv", &factors()).unwrap();
        assert_eq!(q, p[..1]);
    }

    #[test]
    fn bad_files_name_the_line_column_and_factor() {
        assert_eq!(
            msg("0.5 10 tie\n0.5 10\n"),
            "s.txt:2: 2 values, expected 3 (one per factor: a, b, c)"
        );
        assert_eq!(
            msg("0.5 1000 tie\n"),
            "s.txt:1:2: `1000` for `b`: expected a number in [1, 100] (log scale)"
        );
        assert_eq!(
            msg("# x\n0.5 10 draw\n"),
            "s.txt:2:3: `draw` for `c`: expected one of tie, replay"
        );
        assert_eq!(
            msg("x 10 tie\n"),
            "s.txt:1:1: `x` for `a`: expected a number in [0, 1]"
        );
        assert_eq!(
            msg("a,b\n0.5,10\n"),
            "s.txt:1: header has no column `c` (the factors are a, b, c)"
        );
        assert_eq!(msg("a,a,c\n"), "s.txt:1:2: header names `a` twice");
        assert_eq!(msg("a,b,c\n0.5,,tie\n"), "s.txt:2:2: empty value for `b`");
        assert_eq!(msg("# only a comment\n"), "s.txt:1: no sample rows");
        assert_eq!(msg(""), "s.txt:1: no sample rows");
    }
}
