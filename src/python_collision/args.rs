//! Argument checks of the collision bindings: rigid transforms, joint rows, capsule rows,
//! the obstacle arrays, the serial chain arrays, and the result dictionary.

use numpy::ndarray::{ArrayView1, ArrayView2, ArrayView3};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::collision::{
    Body, Joints, LinkChain, Obstacle, Shape, Verdict, MAX_CAPSULES, MAX_JOINTS,
};
use crate::kinematics::numeric::{Chain, JointKind};
use crate::kinematics::Affine;

pub(crate) fn err<T>(msg: impl Into<String>) -> PyResult<T> {
    Err(PyValueError::new_err(msg.into()))
}

pub(crate) fn finite(v: impl IntoIterator<Item = f64>, name: &str) -> PyResult<()> {
    if v.into_iter().all(f64::is_finite) {
        Ok(())
    } else {
        err(format!("{name} must hold finite numbers"))
    }
}

/// An array shape as Python prints it: `(6, 3)`, `(7,)`.
pub(crate) fn shape(s: &[usize]) -> String {
    match s {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            s.iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A rigid transform from a 4 x 4 view: finite, last row [0, 0, 0, 1], rotation orthonormal.
pub(crate) fn rigid(t: ArrayView2<'_, f64>, name: &str) -> PyResult<Affine> {
    if t.shape() != [4, 4] {
        return err(format!("{name} must be 4 x 4 matrices"));
    }
    finite(t.iter().copied(), name)?;
    let last = [t[[3, 0]], t[[3, 1]], t[[3, 2]], t[[3, 3]]];
    if last != [0.0, 0.0, 0.0, 1.0] {
        return err(format!("{name}: the last row must be [0, 0, 0, 1]"));
    }
    for i in 0..3 {
        for j in 0..3 {
            let d: f64 = (0..3).map(|k| t[[k, i]] * t[[k, j]]).sum();
            let want = if i == j { 1.0 } else { 0.0 };
            if (d - want).abs() > 1e-6 {
                return err(format!("{name}: the rotation part must be orthonormal"));
            }
        }
    }
    Ok(std::array::from_fn(|r| std::array::from_fn(|c| t[[r, c]])))
}

pub(super) fn rigids(t: ArrayView3<'_, f64>, n: usize, name: &str) -> PyResult<Vec<Affine>> {
    if t.shape() != [n, 4, 4] {
        return err(format!(
            "{name} has shape {}, expected ({n}, 4, 4)",
            shape(t.shape())
        ));
    }
    t.outer_iter().map(|m| rigid(m, name)).collect()
}

/// Joint rows (n, dof), zero-padded to [`Joints`].
pub(super) fn rows(
    q: ArrayView2<'_, f64>,
    n: usize,
    dof: usize,
    name: &str,
) -> PyResult<Vec<Joints>> {
    if q.shape() != [n, dof] {
        return err(format!(
            "{name} has shape {}, expected ({n}, {dof})",
            shape(q.shape())
        ));
    }
    finite(q.iter().copied(), name)?;
    Ok(q.outer_iter()
        .map(|r| {
            let mut out = [0.0; MAX_JOINTS];
            for (o, &x) in out.iter_mut().zip(r.iter()) {
                *o = x;
            }
            out
        })
        .collect())
}

pub(super) fn vec3(v: ArrayView1<'_, f64>, name: &str) -> PyResult<[f64; 3]> {
    if v.len() != 3 {
        return err(format!("{name} must hold 3 numbers"));
    }
    finite(v.iter().copied(), name)?;
    Ok([v[0], v[1], v[2]])
}

pub(super) fn nonneg3(v: ArrayView1<'_, f64>, name: &str) -> PyResult<[f64; 3]> {
    let h = vec3(v, name)?;
    if h.iter().any(|&x| x < 0.0) {
        return err(format!("{name} must be non-negative"));
    }
    Ok(h)
}

/// Capsule rows [frame, ax, ay, az, bx, by, bz, radius] with the vs-base flags; frames in
/// `0..=dof`.
pub(super) fn capsules(
    c: ArrayView2<'_, f64>,
    vs_base: &[bool],
    dof: usize,
    name: &str,
) -> PyResult<Vec<Body>> {
    if c.ncols() != 8 || c.nrows() != vs_base.len() {
        return err(format!(
            "{name} has shape {}, expected ({}, 8) to match caps_vs_base",
            shape(c.shape()),
            vs_base.len()
        ));
    }
    finite(c.iter().copied(), name)?;
    c.outer_iter()
        .zip(vs_base)
        .map(|(r, &flag)| {
            if !(0.0..=dof as f64).contains(&r[0]) || r[0].fract() != 0.0 {
                return err(format!(
                    "{name}: capsule frame must be an integer in 0..={dof}, got {}",
                    r[0]
                ));
            }
            if r[7] < 0.0 {
                return err(format!("{name}: capsule radius must be non-negative"));
            }
            Ok(Body {
                frame: r[0] as usize,
                a: [r[1], r[2], r[3]],
                b: [r[4], r[5], r[6]],
                radius: r[7],
                vs_base: flag,
            })
        })
        .collect()
}

fn margins(m: &[f64], n: usize, name: &str) -> PyResult<()> {
    if m.len() != n {
        return err(format!("{name} must have length {n}"));
    }
    if m.iter().any(|x| !x.is_finite() || *x < 0.0) {
        return err(format!("{name} must hold finite non-negative margins"));
    }
    Ok(())
}

/// Fixed boxes and objects from their arrays.
pub(super) struct World {
    pub(super) fixed: Vec<Obstacle>,
    pub(super) objects: Vec<Obstacle>,
}

#[allow(clippy::too_many_arguments)]
pub(super) fn world_from(
    fixed_t: &PyReadonlyArray3<'_, f64>,
    fixed_half: &PyReadonlyArray2<'_, f64>,
    fixed_margin: &PyReadonlyArray1<'_, f64>,
    obj_t: &PyReadonlyArray3<'_, f64>,
    obj_kind: &PyReadonlyArray1<'_, u8>,
    obj_size: &PyReadonlyArray2<'_, f64>,
    obj_margin: &PyReadonlyArray1<'_, f64>,
) -> PyResult<World> {
    let fh = fixed_half.as_array();
    let nf = fh.nrows();
    if fh.ncols() != 3 {
        return err("fixed_half must have shape (F, 3)");
    }
    let ft = rigids(fixed_t.as_array(), nf, "fixed_T")?;
    let fm = fixed_margin.as_slice()?;
    margins(fm, nf, "fixed_margin")?;
    let mut fixed = Vec::with_capacity(nf);
    for k in 0..nf {
        fixed.push(Obstacle {
            t_world: ft[k],
            shape: Shape::Box {
                half: nonneg3(fh.row(k), "fixed_half")?,
            },
            margin: fm[k],
        });
    }
    let kind = obj_kind.as_slice()?;
    let nm = kind.len();
    let os = obj_size.as_array();
    if os.shape() != [nm, 3] {
        return err(format!("obj_size must have shape ({nm}, 3)"));
    }
    let ot = rigids(obj_t.as_array(), nm, "obj_T")?;
    let om = obj_margin.as_slice()?;
    margins(om, nm, "obj_margin")?;
    // Pair targets are u16: fixed boxes, the base, objects, then capsules.
    if nf + 1 + nm + MAX_CAPSULES > u16::MAX as usize {
        return err("too many fixed obstacles and objects (at most 65,000 together)");
    }
    let mut objects = Vec::with_capacity(nm);
    for j in 0..nm {
        let s = nonneg3(os.row(j), "obj_size")?;
        let shape = match kind[j] {
            0 => Shape::Box { half: s },
            1 => Shape::Cylinder {
                radius: s[0],
                half_height: s[2],
            },
            k => return err(format!("obj_kind must be 0 (box) or 1 (cylinder), got {k}")),
        };
        objects.push(Obstacle {
            t_world: ot[j],
            shape,
            margin: om[j],
        });
    }
    Ok(World { fixed, objects })
}

pub(super) fn resolution_ok(r: f64) -> PyResult<f64> {
    if r.is_finite() && r > 0.0 {
        Ok(r)
    } else {
        err("resolution must be a positive length in m")
    }
}

pub(super) fn result_dict<'py>(
    py: Python<'py>,
    v: &[Verdict],
    m: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let codes: Vec<u8> = v.iter().map(|x| x.excluded as u8).collect();
    let mut hits = numpy::ndarray::Array2::from_elem((v.len(), m), false);
    for (i, x) in v.iter().enumerate() {
        for (j, &h) in x.hits.iter().enumerate() {
            hits[[i, j]] = h;
        }
    }
    d.set_item("excluded", codes.into_pyarray(py))?;
    d.set_item("hits", hits.into_pyarray(py))?;
    d.set_item("configs_checked", v.iter().map(|x| x.configs).sum::<u64>())?;
    Ok(d)
}

/// A URDF chain of 6 or 7 joints for the collision checks from `origins` (D, 4, 4), `axes`
/// (D, 3), `prismatic` (D,) and `tip` (4, 4): the checks of the IK bindings' chains
/// (`Chain::new`: shapes, one entry per joint, finite transforms, non-zero finite axes),
/// plus rigid transforms (the displacement bound needs them) and D in 6..=7.
pub(crate) fn link_chain_from(
    origins: &PyReadonlyArray3<'_, f64>,
    axes: &PyReadonlyArray2<'_, f64>,
    prismatic: &PyReadonlyArray1<'_, bool>,
    tip: &PyReadonlyArray2<'_, f64>,
) -> PyResult<LinkChain> {
    let (o, a, t) = (origins.as_array(), axes.as_array(), tip.as_array());
    if o.shape()[1..] != [4, 4] || a.shape()[1] != 3 || t.shape() != [4, 4] {
        return err(format!(
            "origins must have shape (D, 4, 4), axes (D, 3) and tip (4, 4); got {}, {}, {}",
            shape(o.shape()),
            shape(a.shape()),
            shape(t.shape())
        ));
    }
    let dof = o.shape()[0];
    if !(6..=7).contains(&dof) {
        return err(format!(
            "origins: the collision checks take chains of 6 or 7 joints, got D = {dof}"
        ));
    }
    let p = prismatic.as_array();
    if a.shape()[0] != dof || p.len() != dof {
        return err(format!(
            "axes has shape {} and prismatic {}, expected ({dof}, 3) and ({dof},) to match \
             origins",
            shape(a.shape()),
            shape(p.shape())
        ));
    }
    let origins: Vec<Affine> = o
        .outer_iter()
        .map(|m| rigid(m, "origins"))
        .collect::<PyResult<_>>()?;
    let axes: Vec<[f64; 3]> = a.outer_iter().map(|v| [v[0], v[1], v[2]]).collect();
    let prismatic: Vec<bool> = p.to_vec();
    let tip = rigid(t, "tip")?;
    // The IK bindings' checks, by building their chain (limits do not matter here).
    let kinds = JointKind::from_flags(prismatic.iter().copied());
    let (lo, hi) = (vec![-1.0; dof], vec![1.0; dof]);
    Chain::new(&origins, &axes, &kinds, &tip, &lo, &hi).map_err(PyValueError::new_err)?;
    LinkChain::new(&origins, &axes, &prismatic, &tip).map_err(PyValueError::new_err)
}
