//! Parsing of comma-separated number lists given on the command line (`--q 0,0.6,...`).

use super::UsageError;

/// Parses `"a,b,c"` into numbers; names the offending item on error.
pub(crate) fn parse_list(flag: &str, text: &str) -> Result<Vec<f64>, UsageError> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(Vec::new());
    }
    text.split(',')
        .enumerate()
        .map(|(i, item)| {
            let item = item.trim();
            let v: f64 = item.parse().map_err(|_| {
                UsageError(format!("{flag}: item {} ('{item}') is not a number", i + 1))
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(UsageError(format!(
                    "{flag}: item {} is {v}, expected a finite number",
                    i + 1
                )))
            }
        })
        .collect()
}

/// Parses a list that must have exactly `expected` values.
pub(crate) fn parse_exact(
    flag: &str,
    text: &str,
    expected: usize,
    what: &str,
) -> Result<Vec<f64>, UsageError> {
    let v = parse_list(flag, text)?;
    if v.len() != expected {
        return Err(UsageError(format!(
            "{flag}: {} values given, {what} needs {expected}",
            v.len()
        )));
    }
    Ok(v)
}
