//! The CSV sink's files read back: a header and rows of text fields.

use std::path::Path;

pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(path: &Path) -> Csv {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        Csv { header, rows }
    }

    /// The index of column `name`.
    pub fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    /// Every row as numbers; the `mode` column and empty fields are NaN.
    pub fn numeric(&self) -> Vec<Vec<f64>> {
        let mode = self.col("mode");
        self.rows
            .iter()
            .map(|r| {
                r.iter()
                    .enumerate()
                    .map(|(i, x)| {
                        if i == mode || x.is_empty() {
                            f64::NAN
                        } else {
                            x.parse().unwrap()
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// The columns `names` of every row, as numbers.
    pub fn floats<const N: usize>(&self, names: [&str; N]) -> Vec<[f64; N]> {
        let cols = names.map(|n| self.col(n));
        self.rows
            .iter()
            .map(|r| cols.map(|i| r[i].parse::<f64>().unwrap()))
            .collect()
    }
}
