//! PyO3 bindings of the capsule checks (`reachability.rs`), registered by `python.rs`.

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::kinematics::Affine;
use crate::python::dh_from;
use crate::reachability::{self, Aabb, Capsule};

/// The top 3 x 4 of a homogeneous matrix read entry by entry.
fn affine_at(t: impl Fn(usize, usize) -> f64) -> Affine {
    std::array::from_fn(|r| std::array::from_fn(|c| t(r, c)))
}

fn vec3(v: &PyReadonlyArray1<'_, f64>, name: &str) -> PyResult<[f64; 3]> {
    let s = v.as_slice()?;
    if s.len() != 3 {
        return Err(PyValueError::new_err(format!("{name} must hold 3 numbers")));
    }
    Ok([s[0], s[1], s[2]])
}

/// Whether each row of configurations clears the table and base boxes (see `rows_clear`).
///
/// `samples` (M, S, 6); `t_table_arm` (M, 4, 4); `t_base_arm` (4, 4); `caps` (C, 8) rows of
/// [frame, ax, ay, az, bx, by, bz, radius]; `vs_base` (C,) 0/1; boxes as lo/hi 3-vectors.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn capsules_clear<'py>(
    py: Python<'py>,
    dh: PyReadonlyArray1<'py, f64>,
    samples: PyReadonlyArray3<'py, f64>,
    t_table_arm: PyReadonlyArray3<'py, f64>,
    t_base_arm: PyReadonlyArray2<'py, f64>,
    caps: PyReadonlyArray2<'py, f64>,
    vs_base: PyReadonlyArray1<'py, bool>,
    table_lo: PyReadonlyArray1<'py, f64>,
    table_hi: PyReadonlyArray1<'py, f64>,
    base_lo: PyReadonlyArray1<'py, f64>,
    base_hi: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    let p = dh_from(&dh)?;
    let s = samples.as_array();
    let (m, ns) = (s.shape()[0], s.shape()[1]);
    if s.shape()[2] != 6 {
        return Err(PyValueError::new_err("samples must have shape (M, S, 6)"));
    }
    let tt = t_table_arm.as_array();
    if tt.shape() != [m, 4, 4] {
        return Err(PyValueError::new_err(
            "t_table_arm must have shape (M, 4, 4)",
        ));
    }
    let tb = t_base_arm.as_array();
    if tb.shape() != [4, 4] {
        return Err(PyValueError::new_err("t_base_arm must have shape (4, 4)"));
    }
    let c = caps.as_array();
    let vb = vs_base.as_slice()?;
    if c.ncols() != 8 || vb.len() != c.nrows() {
        return Err(PyValueError::new_err(
            "caps must be (C, 8) and vs_base (C,)",
        ));
    }
    let mut capsules = Vec::with_capacity(c.nrows());
    for (r, &flag) in c.outer_iter().zip(vb) {
        let frame = r[0];
        if !(0.0..=6.0).contains(&frame) || frame.fract() != 0.0 {
            return Err(PyValueError::new_err(
                "capsule frame must be an integer in 0..=6",
            ));
        }
        capsules.push(Capsule {
            frame: frame as usize,
            a: [r[1], r[2], r[3]],
            b: [r[4], r[5], r[6]],
            radius: r[7],
            vs_base: flag,
        });
    }
    let rows: Vec<Vec<[f64; 6]>> = (0..m)
        .map(|i| {
            (0..ns)
                .map(|k| {
                    let mut q = [0.0; 6];
                    for (j, qj) in q.iter_mut().enumerate() {
                        *qj = s[[i, k, j]];
                    }
                    q
                })
                .collect()
        })
        .collect();
    let tts: Vec<Affine> = (0..m).map(|i| affine_at(|r, c| tt[[i, r, c]])).collect();
    let t_base = affine_at(|r, c| tb[[r, c]]);
    let table = Aabb {
        lo: vec3(&table_lo, "table_lo")?,
        hi: vec3(&table_hi, "table_hi")?,
    };
    let base = Aabb {
        lo: vec3(&base_lo, "base_lo")?,
        hi: vec3(&base_hi, "base_hi")?,
    };
    let out =
        py.detach(|| reachability::rows_clear(&p, &rows, &tts, &t_base, &capsules, &table, &base));
    Ok(out.into_pyarray(py))
}

/// Adds this module's functions to `tableclear._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(capsules_clear, m)?)?;
    Ok(())
}
