//! Sparse symmetric factorisation with faer: the pattern of the lower
//! triangle is fixed by the bond graph and the free degrees of freedom, so
//! it (and its symbolic Cholesky) is built once and only values change.

use crate::error::{Error, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LdltRef, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

/// Lower-triangular CSC pattern of a symmetric matrix.
#[derive(Debug, Clone)]
pub struct LowerPattern {
    pub n: usize,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
}

impl LowerPattern {
    /// Builds the pattern from (row, col) pairs with row ≥ col (duplicates allowed).
    pub fn from_entries(n: usize, mut entries: Vec<(usize, usize)>) -> Self {
        entries.sort_unstable_by_key(|&(r, c)| (c, r));
        entries.dedup();
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::with_capacity(entries.len());
        for &(r, c) in &entries {
            debug_assert!(r >= c);
            col_ptr[c + 1] += 1;
            row_idx.push(r);
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        LowerPattern {
            n,
            col_ptr,
            row_idx,
        }
    }

    /// Slot of (row, col), row ≥ col, in the values array.
    pub fn slot(&self, row: usize, col: usize) -> usize {
        let rows = &self.row_idx[self.col_ptr[col]..self.col_ptr[col + 1]];
        self.col_ptr[col] + rows.binary_search(&row).expect("entry in pattern")
    }

    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
    }
}

/// A symbolic Cholesky analysis reusable for every matrix of one pattern.
pub struct Factorizer {
    symbolic: SymbolicCholesky<usize>,
    par: Par,
}

/// Values of a numeric factor made by one [`Factorizer`]: LLᵀ for a
/// positive definite matrix, LDLᵀ (no pivoting) for a mildly indefinite one.
pub struct Factor {
    values: Vec<f64>,
    indefinite: bool,
}

impl Factor {
    /// Whether this is the LDLᵀ factor of a matrix LLᵀ refused.
    pub fn is_indefinite(&self) -> bool {
        self.indefinite
    }
}

impl Factorizer {
    /// `order` is the elimination order (new position → row), e.g. from
    /// nested dissection; None uses approximate minimum degree.
    pub fn new(pattern: &LowerPattern, order: Option<&[usize]>, par: Par) -> Result<Self> {
        let inverse: Option<Vec<usize>> = order.map(|fwd| {
            let mut inv = vec![0usize; fwd.len()];
            for (k, &p) in fwd.iter().enumerate() {
                inv[p] = k;
            }
            inv
        });
        let ordering = match (order, &inverse) {
            (Some(fwd), Some(inv)) => {
                SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, pattern.n))
            }
            _ => SymmetricOrdering::Amd,
        };
        let symbolic = factorize_symbolic_cholesky(
            pattern.symbolic(),
            Side::Lower,
            ordering,
            Default::default(),
        )
        .map_err(|e| Error::Solver(format!("symbolic factorisation: {e:?}")))?;
        Ok(Factorizer { symbolic, par })
    }

    /// Number of nonzeros of the factor (a measure of fill-in and memory).
    pub fn factor_nnz(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Numeric LLᵀ of A + σI with σ = `shift` × max diagonal. The shift lets
    /// a positive *semi*-definite tangent be factorised when global floppy
    /// modes remain (rigid translations, BCC/SC gear rotations): their
    /// vectors do not change with the configuration, and because σI is a
    /// multiple of the identity, (A + σI)⁻¹ g stays orthogonal to them when g
    /// is, so they stay unexcited; Newton removes the O(σ/λ) error in the
    /// stiff modes. A negative pivot beyond the shift means the tangent is
    /// indefinite (an instability under load) and is reported as such.
    pub fn factor(&self, pattern: &LowerPattern, values: &[f64], shift: f64) -> Result<Factor> {
        let max_diag = (0..pattern.n)
            .map(|c| values[pattern.col_ptr[c]])
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let sigma = shift * max_diag;
        let mut shifted = values.to_vec();
        for c in 0..pattern.n {
            shifted[pattern.col_ptr[c]] += sigma;
        }
        let values = &shifted;
        let reg = LltRegularization::default();
        let mut l = vec![0.0f64; self.symbolic.len_val()];
        let a = SparseColMatRef::new(pattern.symbolic(), values);
        let mut mem = MemBuffer::try_new(
            self.symbolic
                .factorize_numeric_llt_scratch::<f64>(self.par, Default::default()),
        )
        .map_err(|_| Error::Solver("out of memory for the factorisation scratch".into()))?;
        self.symbolic
            .factorize_numeric_llt(&mut l, a, Side::Lower, reg, self.par, MemStack::new(&mut mem), Default::default())
            .map_err(|_| {
                Error::UnstableLattice(
                    "the tangent stiffness is indefinite: the specimen has a mode of negative stiffness under this load (buckling or a mechanism)".into(),
                )
            })?;
        Ok(Factor {
            values: l,
            indefinite: false,
        })
    }

    /// LDLᵀ of A + σI (no pivoting), for a tangent that LLᵀ refuses
    /// because a prestress has made some near-zero mode slightly negative:
    /// Newton with the exact indefinite tangent still converges to the
    /// equilibrium, whose stability is then checked separately.
    pub fn factor_indefinite(
        &self,
        pattern: &LowerPattern,
        values: &[f64],
        shift: f64,
    ) -> Result<Factor> {
        let max_diag = (0..pattern.n)
            .map(|c| values[pattern.col_ptr[c]])
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let mut shifted = values.to_vec();
        for c in 0..pattern.n {
            shifted[pattern.col_ptr[c]] += shift * max_diag;
        }
        let mut l = vec![0.0f64; self.symbolic.len_val()];
        let a = SparseColMatRef::new(pattern.symbolic(), &shifted);
        let mut mem = MemBuffer::try_new(
            self.symbolic
                .factorize_numeric_ldlt_scratch::<f64>(self.par, Default::default()),
        )
        .map_err(|_| Error::Solver("out of memory for the factorisation scratch".into()))?;
        self.symbolic
            .factorize_numeric_ldlt(
                &mut l,
                a,
                Side::Lower,
                LdltRegularization::default(),
                self.par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|_| {
                Error::UnstableLattice("the tangent stiffness is singular under this load".into())
            })?;
        if l.iter().any(|v| !v.is_finite()) {
            return Err(Error::UnstableLattice(
                "the tangent stiffness is singular under this load".into(),
            ));
        }
        Ok(Factor {
            values: l,
            indefinite: true,
        })
    }

    /// Solves A x = b in place with a factor of A made by this factorizer.
    pub fn solve_in_place(&self, factor: &Factor, b: &mut [f64]) {
        let n = b.len();
        let mut mem = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(1, self.par));
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        if factor.indefinite {
            LdltRef::new(&self.symbolic, &factor.values).solve_in_place_with_conj(
                Conj::No,
                rhs,
                self.par,
                MemStack::new(&mut mem),
            );
        } else {
            LltRef::new(&self.symbolic, &factor.values).solve_in_place_with_conj(
                Conj::No,
                rhs,
                self.par,
                MemStack::new(&mut mem),
            );
        }
    }
}

impl LowerPattern {
    /// y = (A + σI) x for the symmetric matrix whose lower triangle is
    /// `values` (sequential: the same bits for any thread count).
    pub fn sym_matvec(&self, values: &[f64], sigma: f64, x: &[f64], y: &mut [f64]) {
        y.iter_mut().zip(x).for_each(|(yi, xi)| *yi = sigma * xi);
        for c in 0..self.n {
            let xc = x[c];
            let mut acc = 0.0;
            let range = self.col_ptr[c]..self.col_ptr[c + 1];
            for (&r, &v) in self.row_idx[range.clone()].iter().zip(&values[range]) {
                y[r] += v * xc;
                if r != c {
                    acc += v * x[r];
                }
            }
            y[c] += acc;
        }
    }
}
