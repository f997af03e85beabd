//! PyO3 bindings of the numerical IK of serial chains (`kinematics::numeric`), registered by
//! `python.rs`.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::kinematics::numeric::{Chain, JointKind, NumericOptions};
use crate::kinematics::Affine;
use crate::python::pose_batch;

fn affine(m: impl Fn(usize, usize) -> f64) -> Affine {
    std::array::from_fn(|r| std::array::from_fn(|c| m(r, c)))
}

/// A chain from its arrays: origins (D, 4, 4), axes (D, 3), prismatic (D,), tip (4, 4),
/// lower and upper (D,).
fn chain_from(
    origins: &PyReadonlyArray3<'_, f64>,
    axes: &PyReadonlyArray2<'_, f64>,
    prismatic: &PyReadonlyArray1<'_, bool>,
    tip: &PyReadonlyArray2<'_, f64>,
    lower: &PyReadonlyArray1<'_, f64>,
    upper: &PyReadonlyArray1<'_, f64>,
) -> PyResult<Chain> {
    let (o, a, t) = (origins.as_array(), axes.as_array(), tip.as_array());
    if o.shape()[1..] != [4, 4] || a.shape()[1] != 3 || t.shape() != [4, 4] {
        return Err(PyValueError::new_err(
            "origins must have shape (D, 4, 4), axes (D, 3) and tip (4, 4)",
        ));
    }
    let origins: Vec<Affine> = o.outer_iter().map(|m| affine(|r, c| m[[r, c]])).collect();
    let axes: Vec<[f64; 3]> = a.outer_iter().map(|v| [v[0], v[1], v[2]]).collect();
    let kinds = JointKind::from_flags(prismatic.as_array().iter().copied());
    let lower: Vec<f64> = lower.as_array().to_vec();
    let upper: Vec<f64> = upper.as_array().to_vec();
    Chain::new(
        &origins,
        &axes,
        &kinds,
        &affine(|r, c| t[[r, c]]),
        &lower,
        &upper,
    )
    .map_err(PyValueError::new_err)
}

/// Tip poses of a serial chain for joint vectors (N, D) -> (N, 4, 4).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn chain_fk<'py>(
    py: Python<'py>,
    origins: PyReadonlyArray3<'py, f64>,
    axes: PyReadonlyArray2<'py, f64>,
    prismatic: PyReadonlyArray1<'py, bool>,
    tip: PyReadonlyArray2<'py, f64>,
    lower: PyReadonlyArray1<'py, f64>,
    upper: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let chain = chain_from(&origins, &axes, &prismatic, &tip, &lower, &upper)?;
    let q = q.as_array();
    if q.ncols() != chain.dof() {
        return Err(PyValueError::new_err(format!(
            "q must have shape (N, {})",
            chain.dof()
        )));
    }
    let mut out = Array3::<f64>::zeros((q.nrows(), 4, 4));
    for (row, mut m) in q.outer_iter().zip(out.outer_iter_mut()) {
        let t = chain.fk(&row.to_vec());
        for r in 0..3 {
            for c in 0..4 {
                m[[r, c]] = t[r][c];
            }
        }
        m[[3, 3]] = 1.0;
    }
    Ok(out.into_pyarray(py))
}

/// Distinct IK solutions within the limits for tip poses (N, 4, 4), by Levenberg-Marquardt
/// from deterministic seeds (see `kinematics::numeric`).
///
/// Returns `(q, counts)`: (N, max_solutions, D) joint values (unused slots NaN) and (N,)
/// solution counts. `redundant_joint < 0` means the last joint.
#[pyfunction]
#[pyo3(signature = (origins, axes, prismatic, tip, lower, upper, targets, max_solutions = 8,
    n_seeds = 48, max_iters = 20, tol = 1e-6, min_distance = 1e-3, warm_start = true,
    redundant_joint = -1, redundant_samples = 8, table_size = 4096))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn numeric_ik<'py>(
    py: Python<'py>,
    origins: PyReadonlyArray3<'py, f64>,
    axes: PyReadonlyArray2<'py, f64>,
    prismatic: PyReadonlyArray1<'py, bool>,
    tip: PyReadonlyArray2<'py, f64>,
    lower: PyReadonlyArray1<'py, f64>,
    upper: PyReadonlyArray1<'py, f64>,
    targets: PyReadonlyArray3<'py, f64>,
    max_solutions: usize,
    n_seeds: usize,
    max_iters: usize,
    tol: f64,
    min_distance: f64,
    warm_start: bool,
    redundant_joint: i64,
    redundant_samples: usize,
    table_size: usize,
) -> PyResult<(Bound<'py, PyArray3<f64>>, Bound<'py, PyArray1<i64>>)> {
    let chain = chain_from(&origins, &axes, &prismatic, &tip, &lower, &upper)?;
    let dof = chain.dof();
    if !(6..=7).contains(&dof) {
        return Err(PyValueError::new_err(format!(
            "numeric_ik solves chains of 6 or 7 joints, this one has {dof}"
        )));
    }
    if !(tol.is_finite() && tol > 0.0 && min_distance.is_finite() && min_distance >= 0.0) {
        return Err(PyValueError::new_err(
            "tol must be positive and min_distance non-negative",
        ));
    }
    let r = if redundant_joint < 0 {
        dof - 1
    } else {
        redundant_joint as usize
    };
    if r >= dof {
        return Err(PyValueError::new_err(format!(
            "redundant_joint {redundant_joint} is not a joint of this {dof}-joint chain"
        )));
    }
    let (n, flat) = pose_batch(&targets)?;
    let flat: &[f64] = &flat;
    let opt = NumericOptions {
        max_solutions,
        n_seeds,
        max_iters,
        tol,
        min_distance,
        warm_start,
        redundant_joint: r,
        redundant_samples,
        table_size,
    };
    let (q, counts) = py.detach(|| {
        let mut q = vec![0.0; n * max_solutions * dof];
        let mut counts = vec![0u32; n];
        chain.ik_batch(flat, &opt, &mut q, &mut counts);
        (q, counts)
    });
    let q = Array3::from_shape_vec((n, max_solutions, dof), q).expect("shape matches buffer");
    let counts = Array1::from_iter(counts.into_iter().map(i64::from));
    Ok((q.into_pyarray(py), counts.into_pyarray(py)))
}

/// One IK solution per target from its own seed (tracking); see `_core.pyi`.
#[pyfunction]
#[pyo3(signature = (origins, axes, prismatic, tip, lower, upper, targets, seeds, max_iters = 20,
    tol = 1e-6))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn numeric_ik_near<'py>(
    py: Python<'py>,
    origins: PyReadonlyArray3<'py, f64>,
    axes: PyReadonlyArray2<'py, f64>,
    prismatic: PyReadonlyArray1<'py, bool>,
    tip: PyReadonlyArray2<'py, f64>,
    lower: PyReadonlyArray1<'py, f64>,
    upper: PyReadonlyArray1<'py, f64>,
    targets: PyReadonlyArray3<'py, f64>,
    seeds: PyReadonlyArray2<'py, f64>,
    max_iters: usize,
    tol: f64,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<bool>>)> {
    let chain = chain_from(&origins, &axes, &prismatic, &tip, &lower, &upper)?;
    let dof = chain.dof();
    if !(tol.is_finite() && tol > 0.0) {
        return Err(PyValueError::new_err("tol must be positive"));
    }
    let (n, flat) = pose_batch(&targets)?;
    let s = seeds.as_array();
    if s.shape() != [n, dof] {
        return Err(PyValueError::new_err(format!(
            "seeds has shape {:?}, expected ({n}, {dof})",
            s.shape()
        )));
    }
    if !flat.iter().chain(s.iter()).all(|v| v.is_finite()) {
        return Err(PyValueError::new_err("targets and seeds must be finite"));
    }
    let seed: Vec<f64> = s.iter().copied().collect();
    let opt = NumericOptions {
        max_iters,
        tol,
        ..NumericOptions::default()
    };
    let (q, ok) = py.detach(|| {
        let mut q = vec![0.0; n * dof];
        let mut ok = vec![false; n];
        chain.ik_near_batch(&flat, &seed, &opt, &mut q, &mut ok);
        (q, ok)
    });
    let q = Array2::from_shape_vec((n, dof), q).expect("shape matches buffer");
    Ok((q.into_pyarray(py), Array1::from_vec(ok).into_pyarray(py)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(chain_fk, m)?)?;
    m.add_function(wrap_pyfunction!(numeric_ik, m)?)?;
    m.add_function(wrap_pyfunction!(numeric_ik_near, m)?)?;
    Ok(())
}
