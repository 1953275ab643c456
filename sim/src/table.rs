//! CSV tables through the `csv` crate: a table is a list of records that serde serialises, its
//! header their field names, so a header and its rows cannot drift apart; tables whose columns
//! depend on the data (the trace's joints, the spectra's modes) name each column beside its value.

/// `records` as CSV, the header from their field names (`None` fields are empty).
pub fn csv_of<R: serde::Serialize>(records: impl IntoIterator<Item = R>) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in records {
        // Writing to memory fails only for a record serde cannot flatten, which the types rule out.
        w.serialize(r).expect("a flat record serialises");
    }
    finish(w)
}

/// Rows of (column name, value) as CSV, the header from the first row's names (no rows: an empty
/// table, without a header).
pub fn csv_of_named(rows: impl IntoIterator<Item = Vec<(String, String)>>) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut rows = rows.into_iter().peekable();
    if let Some(first) = rows.peek() {
        w.write_record(first.iter().map(|(n, _)| n))
            .expect("writing to memory");
    }
    for row in rows {
        w.write_record(row.iter().map(|(_, v)| v))
            .expect("writing to memory");
    }
    finish(w)
}

fn finish(w: csv::Writer<Vec<u8>>) -> String {
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// `x` rounded to `decimals` places, for a table meant to be read (its JSON keeps every bit).
pub fn rounded(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    (x * scale).round() / scale
}

/// How often each name occurs, most first (ties by name).
pub fn count_by_name(names: impl IntoIterator<Item = String>) -> Vec<(String, usize)> {
    let mut by: Vec<(String, usize)> = Vec::new();
    for name in names {
        match by.iter_mut().find(|(n, _)| *n == name) {
            Some((_, c)) => *c += 1,
            None => by.push((name, 1)),
        }
    }
    by.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    by
}

/// `name count` pairs joined by commas (`none` for an empty list).
pub fn name_counts(by: &[(String, usize)]) -> String {
    if by.is_empty() {
        return "none".into();
    }
    by.iter()
        .map(|(name, n)| format!("{name} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}
