//! Every committed figure CSV is a rectangular table a standard reader
//! (the `csv` crate, RFC 4180) parses: a header whose cells are quoted
//! where they hold commas, and every row as wide as the header.

mod common;

#[test]
fn every_committed_csv_parses_to_a_rectangular_table() {
    let dir = common::root().join("figures");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    files.sort();
    assert!(files.len() > 20, "only {} CSVs in figures/", files.len());
    let mut bad = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(false)
            .from_path(f)
            .unwrap();
        let width = r.headers().map(|h| h.len());
        let rows: Result<Vec<_>, _> = r.records().collect();
        match (width, rows) {
            (Ok(w), Ok(rows)) if !rows.is_empty() && w > 0 => {}
            (Ok(_), Ok(_)) => bad.push(format!("{name}: no rows")),
            (Err(e), _) | (_, Err(e)) => bad.push(format!("{name}: {e}")),
        }
    }
    assert!(
        bad.is_empty(),
        "CSVs a standard reader rejects:\n{}",
        bad.join("\n")
    );
}
