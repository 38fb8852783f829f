//! Small dense matrices of expressions.

use super::{Graph, Id};

/// A row-major matrix of expression ids.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mat {
    rows: usize,
    cols: usize,
    data: Vec<Id>,
}

impl Mat {
    /// A matrix of zeros.
    pub fn zeros(g: &mut Graph, rows: usize, cols: usize) -> Mat {
        let z = g.zero();
        Mat {
            rows,
            cols,
            data: vec![z; rows * cols],
        }
    }

    /// The identity.
    pub fn identity(g: &mut Graph, n: usize) -> Mat {
        let mut m = Mat::zeros(g, n, n);
        let one = g.one();
        for i in 0..n {
            m.set(i, i, one);
        }
        m
    }

    /// A matrix from rows of ids.
    pub fn from_rows(rows: &[Vec<Id>]) -> Mat {
        let cols = rows.first().map_or(0, |r| r.len());
        assert!(rows.iter().all(|r| r.len() == cols), "ragged rows");
        Mat {
            rows: rows.len(),
            cols,
            data: rows.iter().flatten().copied().collect(),
        }
    }

    /// A matrix of constants.
    pub fn constants(g: &mut Graph, rows: &[&[f64]]) -> Mat {
        let ids: Vec<Vec<Id>> = rows
            .iter()
            .map(|r| r.iter().map(|&x| g.constant(x)).collect())
            .collect();
        Mat::from_rows(&ids)
    }

    /// A column vector.
    pub fn column(entries: &[Id]) -> Mat {
        Mat {
            rows: entries.len(),
            cols: 1,
            data: entries.to_vec(),
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry (i, j).
    pub fn get(&self, i: usize, j: usize) -> Id {
        assert!(i < self.rows && j < self.cols, "index out of range");
        self.data[i * self.cols + j]
    }

    /// Sets entry (i, j).
    pub fn set(&mut self, i: usize, j: usize, x: Id) {
        assert!(i < self.rows && j < self.cols, "index out of range");
        self.data[i * self.cols + j] = x;
    }

    /// The entries, row by row.
    pub fn entries(&self) -> &[Id] {
        &self.data
    }

    /// Row i as a 1 x cols matrix.
    pub fn row(&self, i: usize) -> Mat {
        Mat {
            rows: 1,
            cols: self.cols,
            data: self.data[i * self.cols..(i + 1) * self.cols].to_vec(),
        }
    }

    /// Column j as a vector.
    pub fn col(&self, j: usize) -> Vec<Id> {
        (0..self.rows).map(|i| self.get(i, j)).collect()
    }

    /// The rows `range` as a matrix.
    pub fn rows_of(&self, range: std::ops::Range<usize>) -> Mat {
        Mat {
            rows: range.len(),
            cols: self.cols,
            data: self.data[range.start * self.cols..range.end * self.cols].to_vec(),
        }
    }

    /// The `rows x cols` block whose top-left entry is (r0, c0).
    pub fn block(&self, r0: usize, c0: usize, rows: usize, cols: usize) -> Mat {
        let data = (r0..r0 + rows)
            .flat_map(|i| (c0..c0 + cols).map(move |j| (i, j)))
            .map(|(i, j)| self.get(i, j))
            .collect();
        Mat { rows, cols, data }
    }

    /// Stacks matrices with equal column counts.
    pub fn stack(parts: &[Mat]) -> Mat {
        let cols = parts[0].cols;
        assert!(
            parts.iter().all(|p| p.cols == cols),
            "stacking needs equal widths"
        );
        Mat {
            rows: parts.iter().map(|p| p.rows).sum(),
            cols,
            data: parts.iter().flat_map(|p| p.data.iter().copied()).collect(),
        }
    }

    /// The transpose.
    pub fn transpose(&self) -> Mat {
        let mut data = Vec::with_capacity(self.data.len());
        for j in 0..self.cols {
            for i in 0..self.rows {
                data.push(self.get(i, j));
            }
        }
        Mat {
            rows: self.cols,
            cols: self.rows,
            data,
        }
    }

    /// Entry-wise map.
    pub fn map(&self, g: &mut Graph, mut f: impl FnMut(&mut Graph, Id) -> Id) -> Mat {
        Mat {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().map(|&x| f(g, x)).collect(),
        }
    }

    /// self + other.
    pub fn add(&self, g: &mut Graph, other: &Mat) -> Mat {
        assert_eq!(
            (self.rows, self.cols),
            (other.rows, other.cols),
            "sum of unequal shapes"
        );
        let data = self
            .data
            .iter()
            .zip(&other.data)
            .map(|(&a, &b)| g.add(a, b))
            .collect();
        Mat {
            rows: self.rows,
            cols: self.cols,
            data,
        }
    }

    /// self - other.
    pub fn sub(&self, g: &mut Graph, other: &Mat) -> Mat {
        assert_eq!(
            (self.rows, self.cols),
            (other.rows, other.cols),
            "difference of unequal shapes"
        );
        let data = self
            .data
            .iter()
            .zip(&other.data)
            .map(|(&a, &b)| g.sub(a, b))
            .collect();
        Mat {
            rows: self.rows,
            cols: self.cols,
            data,
        }
    }

    /// s * self.
    pub fn scale(&self, g: &mut Graph, s: Id) -> Mat {
        self.map(g, |g, x| g.mul(s, x))
    }

    /// self * other.
    pub fn mul(&self, g: &mut Graph, other: &Mat) -> Mat {
        assert_eq!(self.cols, other.rows, "product of incompatible shapes");
        let mut data = Vec::with_capacity(self.rows * other.cols);
        let mut terms = Vec::with_capacity(self.cols);
        for i in 0..self.rows {
            for j in 0..other.cols {
                terms.clear();
                for k in 0..self.cols {
                    let p = g.mul(self.get(i, k), other.get(k, j));
                    terms.push(p);
                }
                data.push(g.sum(&terms));
            }
        }
        Mat {
            rows: self.rows,
            cols: other.cols,
            data,
        }
    }

    /// selfᵀ · B · self, symmetric by construction (upper triangle mirrored): the congruence of B.
    pub fn congruence(&self, g: &mut Graph, b: &Mat) -> Mat {
        let bs = b.mul(g, self);
        let n = self.cols;
        let mut out = Mat::zeros(g, n, n);
        let mut terms = Vec::with_capacity(self.rows);
        for i in 0..n {
            for j in i..n {
                terms.clear();
                for k in 0..self.rows {
                    let p = g.mul(self.get(k, i), bs.get(k, j));
                    terms.push(p);
                }
                let x = g.sum(&terms);
                out.set(i, j, x);
                out.set(j, i, x);
            }
        }
        out
    }

    /// The time derivative of every entry.
    pub fn derivative(&self, g: &mut Graph, d: &mut super::TimeDerivative) -> Mat {
        self.map(g, |g, x| d.of(g, x))
    }
}
