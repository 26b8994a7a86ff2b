//! Sparse Cholesky (`LLᵀ`) of a symmetric positive definite matrix by faer, factorised once and
//! reusable for any number of right-hand sides. Sequential, so bit-identical at any thread
//! count.

use crate::error::ReliefError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SparseColMat;
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::{Conj, MatMut, Par, Side};

fn solver_err(e: &dyn std::fmt::Debug) -> ReliefError {
    ReliefError::Solver(format!("{e:?}"))
}

/// The factorisation of an SPD matrix given by its lower triangle (or in full).
pub(crate) struct Cholesky {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
}

impl Cholesky {
    /// Factorises `a` (AMD ordering).
    ///
    /// # Errors
    /// [`ReliefError::Solver`] when faer fails (not positive definite, out of memory).
    pub(crate) fn new(a: &SparseColMat<usize, f64>) -> Result<Self, ReliefError> {
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| solver_err(&e))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let mut mem = MemBuffer::try_new(
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
        )
        .map_err(|e| solver_err(&e))?;
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| solver_err(&e))?;
        Ok(Self { symbolic, values })
    }

    /// Solves `a x = b` in place (`b.len()` must be the matrix size).
    ///
    /// # Errors
    /// [`ReliefError::Solver`] when faer cannot allocate its workspace.
    pub(crate) fn solve_in_place(&self, b: &mut [f64]) -> Result<(), ReliefError> {
        let n = b.len();
        if n == 0 {
            return Ok(());
        }
        let llt = LltRef::<usize, f64>::new(&self.symbolic, &self.values);
        let mut mem = MemBuffer::try_new(self.symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|e| solver_err(&e))?;
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(b, n, 1),
            Par::Seq,
            MemStack::new(&mut mem),
        );
        Ok(())
    }
}
