//! PyO3 bindings: the `tableclear._core` extension module.

use numpy::ndarray::{Array3, ArrayView3};
use numpy::{
    IntoPyArray, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArray3, PyReadwriteArray2, PyReadwriteArray3,
};
use std::borrow::Cow;
use std::mem::MaybeUninit;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::kinematics::{self, IkOptions, Isa, UrDh, MAX_SOLUTIONS};

pub(crate) fn dh_from(dh: &PyReadonlyArray1<'_, f64>) -> PyResult<UrDh> {
    let v = dh.as_slice()?;
    if v.len() != 6 || v.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(
            "dh must hold six finite lengths [d1, a2, a3, d4, d5, d6] in metres",
        ));
    }
    Ok(UrDh::from_slice(v))
}

/// The vector unit for the batch inverse: the widest this CPU has unless one is named.
fn isa_from(name: Option<&str>) -> PyResult<Isa> {
    let Some(name) = name else {
        return Ok(Isa::best());
    };
    match Isa::from_name(name) {
        Some(isa) if isa.supported() => Ok(isa),
        Some(_) => Err(PyValueError::new_err(format!(
            "isa={name:?}: this CPU does not support it; supported: {:?}",
            ik_isas()
        ))),
        None => Err(PyValueError::new_err(format!(
            "isa={name:?}: unknown; use one of {:?}",
            Isa::ALL.map(Isa::name)
        ))),
    }
}

/// Vector instruction sets the batch inverse can use on this CPU, widest (the default) first.
#[pyfunction]
fn ik_isas() -> Vec<&'static str> {
    Isa::ALL
        .into_iter()
        .filter(|i| i.supported())
        .map(Isa::name)
        .collect()
}

fn limits_from(v: &PyReadonlyArray1<'_, f64>, name: &str) -> PyResult<[f64; 6]> {
    let s = v.as_slice()?;
    if s.len() != 6 {
        return Err(PyValueError::new_err(format!(
            "{name} must hold six joint limits"
        )));
    }
    let mut out = [0.0; 6];
    out.copy_from_slice(s);
    Ok(out)
}

/// Flange poses in the DH base frame for a batch of joint vectors: (N, 6) -> (N, 4, 4).
#[pyfunction]
fn ur_fk<'py>(
    py: Python<'py>,
    dh: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let p = dh_from(&dh)?;
    let q = q.as_array();
    if q.ncols() != 6 {
        return Err(PyValueError::new_err("q must have shape (N, 6)"));
    }
    let n = q.nrows();
    let rows: Vec<[f64; 6]> = q
        .outer_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
        .collect();
    let out = py.detach(|| {
        let mut out = vec![0.0f64; n * 16];
        out.par_chunks_mut(16)
            .zip(rows.par_iter())
            .for_each(|(m, qi)| {
                let t = kinematics::forward(qi, &p);
                for i in 0..3 {
                    m[i * 4..i * 4 + 4].copy_from_slice(&t[i]);
                }
                m[15] = 1.0;
            });
        out
    });
    let out = Array3::from_shape_vec((n, 4, 4), out).expect("shape matches buffer");
    Ok(out.into_pyarray(py))
}

/// The arm, options and vector unit of an IK call, from its Python arguments.
fn ik_setup(
    dh: &PyReadonlyArray1<'_, f64>,
    lower: &PyReadonlyArray1<'_, f64>,
    upper: &PyReadonlyArray1<'_, f64>,
    tol: f64,
    q6_free: f64,
    isa: Option<&str>,
) -> PyResult<(Isa, UrDh, IkOptions)> {
    let (isa, p) = (isa_from(isa)?, dh_from(dh)?);
    let opt = IkOptions {
        lower: limits_from(lower, "lower")?,
        upper: limits_from(upper, "upper")?,
        tol,
        q6_free,
    };
    Ok((isa, p, opt))
}

fn check_targets(t: &ArrayView3<'_, f64>) -> PyResult<()> {
    if t.shape()[1] != 4 || t.shape()[2] != 4 {
        return Err(PyValueError::new_err("targets must have shape (N, 4, 4)"));
    }
    Ok(())
}

/// A batch of (N, 4, 4) poses as N and their row-major values: C-contiguous input is
/// borrowed as is, other layouts are copied.
pub(crate) fn pose_batch<'a>(
    targets: &'a PyReadonlyArray3<'_, f64>,
) -> PyResult<(usize, Cow<'a, [f64]>)> {
    let t = targets.as_array();
    check_targets(&t)?;
    let flat = match targets.as_slice() {
        Ok(v) => Cow::Borrowed(v),
        Err(_) => Cow::Owned(t.iter().copied().collect()),
    };
    Ok((t.shape()[0], flat))
}

/// Every IK branch for a batch of flange poses in the DH base frame.
///
/// Returns `(q, valid)` with shapes (N, 8, 6) and (N, 8); invalid slots hold zeros.
#[pyfunction]
#[pyo3(signature = (dh, targets, lower, upper, tol = 1e-9, q6_free = 0.0, isa = None))]
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn ur_ik<'py>(
    py: Python<'py>,
    dh: PyReadonlyArray1<'py, f64>,
    targets: PyReadonlyArray3<'py, f64>,
    lower: PyReadonlyArray1<'py, f64>,
    upper: PyReadonlyArray1<'py, f64>,
    tol: f64,
    q6_free: f64,
    isa: Option<&str>,
) -> PyResult<(Bound<'py, PyArray3<f64>>, Bound<'py, PyArray2<bool>>)> {
    let (isa, p, opt) = ik_setup(&dh, &lower, &upper, tol, q6_free, isa)?;
    let (n, flat) = pose_batch(&targets)?;
    let flat: &[f64] = &flat;
    // Outputs come from NumPy's allocator (which asks the kernel for huge pages on large
    // arrays), uninitialised like np.empty: the solver writes every element.
    // SAFETY: the arrays are new and not yet visible to Python; only MaybeUninit views of
    // their buffers are written below, and every element is written before they are returned.
    let q_arr = unsafe { PyArray3::<f64>::new(py, [n, MAX_SOLUTIONS, 6], false) };
    let valid_arr = unsafe { PyArray2::<bool>::new(py, [n, MAX_SOLUTIONS], false) };
    if n > 0 {
        // SAFETY: C-contiguous buffers of exactly these lengths, owned by the new arrays.
        let (q, valid) = unsafe {
            (
                std::slice::from_raw_parts_mut(
                    q_arr.data().cast::<MaybeUninit<f64>>(),
                    n * MAX_SOLUTIONS * 6,
                ),
                std::slice::from_raw_parts_mut(
                    valid_arr.data().cast::<MaybeUninit<bool>>(),
                    n * MAX_SOLUTIONS,
                ),
            )
        };
        py.detach(|| kinematics::inverse_batch_par_uninit(isa, flat, &p, &opt, q, valid));
    }
    Ok((q_arr, valid_arr))
}

// ---------------------------------------------------------------------------------------
// Sequencer bindings (crate::solver).

/// `ur_ik` into caller-owned C-contiguous outputs (N, 8, 6) float64 and (N, 8) bool.
#[pyfunction]
#[pyo3(signature = (dh, targets, lower, upper, q_out, valid_out, tol = 1e-9, q6_free = 0.0, isa = None))]
#[allow(clippy::too_many_arguments)]
fn ur_ik_into<'py>(
    py: Python<'py>,
    dh: PyReadonlyArray1<'py, f64>,
    targets: PyReadonlyArray3<'py, f64>,
    lower: PyReadonlyArray1<'py, f64>,
    upper: PyReadonlyArray1<'py, f64>,
    mut q_out: PyReadwriteArray3<'py, f64>,
    mut valid_out: PyReadwriteArray2<'py, bool>,
    tol: f64,
    q6_free: f64,
    isa: Option<&str>,
) -> PyResult<()> {
    let (isa, p, opt) = ik_setup(&dh, &lower, &upper, tol, q6_free, isa)?;
    let t = targets.as_array();
    check_targets(&t)?;
    let n = t.shape()[0];
    if q_out.as_array().shape() != [n, MAX_SOLUTIONS, 6]
        || valid_out.as_array().shape() != [n, MAX_SOLUTIONS]
    {
        return Err(PyValueError::new_err(format!(
            "outputs must have shapes ({n}, 8, 6) and ({n}, 8) for {n} targets"
        )));
    }
    let flat = targets
        .as_slice()
        .map_err(|_| PyValueError::new_err("targets must be C-contiguous"))?;
    let q = q_out
        .as_slice_mut()
        .map_err(|_| PyValueError::new_err("q_out must be C-contiguous"))?;
    let valid = valid_out
        .as_slice_mut()
        .map_err(|_| PyValueError::new_err("valid_out must be C-contiguous"))?;
    py.detach(|| kinematics::inverse_batch_par(isa, flat, &p, &opt, q, valid));
    Ok(())
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MAX_IK_SOLUTIONS", MAX_SOLUTIONS)?;
    m.add_function(wrap_pyfunction!(ur_fk, m)?)?;
    m.add_function(wrap_pyfunction!(ur_ik, m)?)?;
    m.add_function(wrap_pyfunction!(ur_ik_into, m)?)?;
    m.add_function(wrap_pyfunction!(ik_isas, m)?)?;
    crate::python_solver::register(m)?;
    crate::python_nav::register(m)?;
    crate::python_reach::register(m)?;
    crate::python_collision::register(m)?;
    crate::python_ik::register(m)?;
    Ok(())
}
