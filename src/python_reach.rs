//! PyO3 bindings of the capsule checks (`reachability.rs`), registered by `python.rs`.

use numpy::ndarray::ArrayView3;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::collision::Joints;
use crate::kinematics::Affine;
use crate::python::dh_from;
use crate::python_collision::args::{link_chain_from, shape};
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

/// Capsule rows `[frame, ax, ay, az, bx, by, bz, radius]` (frames in `0..=dof`) with their
/// vs-base flags.
fn capsules_from(
    caps: &PyReadonlyArray2<'_, f64>,
    vs_base: &PyReadonlyArray1<'_, bool>,
    dof: usize,
) -> PyResult<Vec<Capsule>> {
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
        if !(0.0..=dof as f64).contains(&frame) || frame.fract() != 0.0 {
            return Err(PyValueError::new_err(format!(
                "capsule frame must be an integer in 0..={dof}, got {frame}"
            )));
        }
        capsules.push(Capsule {
            frame: frame as usize,
            a: [r[1], r[2], r[3]],
            b: [r[4], r[5], r[6]],
            radius: r[7],
            vs_base: flag,
        });
    }
    Ok(capsules)
}

/// The per-row table poses, the base pose and the two boxes of a capsules check.
struct Boxes {
    tts: Vec<Affine>,
    t_base: Affine,
    table: Aabb,
    base: Aabb,
}

fn boxes_from(
    m: usize,
    t_table_arm: &PyReadonlyArray3<'_, f64>,
    t_base_arm: &PyReadonlyArray2<'_, f64>,
    lims: [&PyReadonlyArray1<'_, f64>; 4],
) -> PyResult<Boxes> {
    let tt = t_table_arm.as_array();
    if tt.shape() != [m, 4, 4] {
        return Err(PyValueError::new_err(format!(
            "t_table_arm has shape {}, expected ({m}, 4, 4)",
            shape(tt.shape())
        )));
    }
    let tb = t_base_arm.as_array();
    if tb.shape() != [4, 4] {
        return Err(PyValueError::new_err("t_base_arm must have shape (4, 4)"));
    }
    Ok(Boxes {
        tts: (0..m).map(|i| affine_at(|r, c| tt[[i, r, c]])).collect(),
        t_base: affine_at(|r, c| tb[[r, c]]),
        table: Aabb {
            lo: vec3(lims[0], "table_lo")?,
            hi: vec3(lims[1], "table_hi")?,
        },
        base: Aabb {
            lo: vec3(lims[2], "base_lo")?,
            hi: vec3(lims[3], "base_hi")?,
        },
    })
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
    let m = s.shape()[0];
    if s.shape()[2] != 6 {
        return Err(PyValueError::new_err("samples must have shape (M, S, 6)"));
    }
    let lims = [&table_lo, &table_hi, &base_lo, &base_hi];
    let b = boxes_from(m, &t_table_arm, &t_base_arm, lims)?;
    let capsules = capsules_from(&caps, &vs_base, 6)?;
    let rows: Vec<Vec<[f64; 6]>> = sample_rows(&s, 6);
    let out = py.detach(|| {
        reachability::rows_clear(&p, &rows, &b.tts, &b.t_base, &capsules, &b.table, &b.base)
    });
    Ok(out.into_pyarray(py))
}

/// [`capsules_clear`] over the link frames of a URDF chain of 6 or 7 joints (see
/// `collision::arm`): `samples` (M, S, D), capsule frames in 0..=D.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn capsules_clear_chain<'py>(
    py: Python<'py>,
    origins: PyReadonlyArray3<'py, f64>,
    axes: PyReadonlyArray2<'py, f64>,
    prismatic: PyReadonlyArray1<'py, bool>,
    tip: PyReadonlyArray2<'py, f64>,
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
    let chain = link_chain_from(&origins, &axes, &prismatic, &tip)?;
    let dof = chain.dof();
    let s = samples.as_array();
    let m = s.shape()[0];
    if s.shape()[2] != dof {
        return Err(PyValueError::new_err(format!(
            "samples has shape {}, expected (M, S, {dof}) for this {dof}-joint chain",
            shape(s.shape())
        )));
    }
    if !s.iter().all(|x| x.is_finite()) {
        return Err(PyValueError::new_err("samples must hold finite numbers"));
    }
    let lims = [&table_lo, &table_hi, &base_lo, &base_hi];
    let b = boxes_from(m, &t_table_arm, &t_base_arm, lims)?;
    let capsules = capsules_from(&caps, &vs_base, dof)?;
    let rows: Vec<Vec<Joints>> = sample_rows(&s, dof);
    let out = py.detach(|| {
        reachability::rows_clear_by(
            |q: &Joints| chain.frames(q),
            &rows,
            &b.tts,
            &b.t_base,
            &capsules,
            &b.table,
            &b.base,
        )
    });
    Ok(out.into_pyarray(py))
}

/// The (M, S, D) samples as M rows of S joint vectors, the first `dof` of `N` entries set.
fn sample_rows<const N: usize>(s: &ArrayView3<'_, f64>, dof: usize) -> Vec<Vec<[f64; N]>> {
    let (m, ns) = (s.shape()[0], s.shape()[1]);
    (0..m)
        .map(|i| {
            (0..ns)
                .map(|k| std::array::from_fn(|j| if j < dof { s[[i, k, j]] } else { 0.0 }))
                .collect()
        })
        .collect()
}

/// Adds this module's functions to `tableclear._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(capsules_clear, m)?)?;
    m.add_function(wrap_pyfunction!(capsules_clear_chain, m)?)?;
    Ok(())
}
