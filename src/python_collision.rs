//! PyO3 bindings of the motion collision checker (`collision/`), registered by `python.rs`.

use numpy::ndarray::{ArrayView1, ArrayView2, ArrayView3};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::collision::{
    check_picks, check_segments, joints, ArmModel, Body, Joints, Leg, LegMode, Obstacle, Payload,
    PickInput, Robot, Scene, Shape, Verdict, MAX_CAPSULES,
};
use crate::kinematics::Affine;
use crate::python::dh_from;

fn err<T>(msg: impl Into<String>) -> PyResult<T> {
    Err(PyValueError::new_err(msg.into()))
}

fn finite(v: impl IntoIterator<Item = f64>, name: &str) -> PyResult<()> {
    if v.into_iter().all(f64::is_finite) {
        Ok(())
    } else {
        err(format!("{name} must hold finite numbers"))
    }
}

/// A rigid transform from a 4 x 4 view: finite, last row [0, 0, 0, 1], rotation orthonormal.
fn rigid(t: ArrayView2<'_, f64>, name: &str) -> PyResult<Affine> {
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

fn rigids(t: ArrayView3<'_, f64>, n: usize, name: &str) -> PyResult<Vec<Affine>> {
    if t.shape() != [n, 4, 4] {
        return err(format!(
            "{name} has shape {:?}, expected ({n}, 4, 4)",
            t.shape()
        ));
    }
    t.outer_iter().map(|m| rigid(m, name)).collect()
}

fn rows6(q: ArrayView2<'_, f64>, n: usize, name: &str) -> PyResult<Vec<Joints>> {
    if q.shape() != [n, 6] {
        return err(format!(
            "{name} has shape {:?}, expected ({n}, 6)",
            q.shape()
        ));
    }
    finite(q.iter().copied(), name)?;
    Ok(q.outer_iter()
        .map(|r| joints(&std::array::from_fn::<f64, 6, _>(|i| r[i])))
        .collect())
}

fn vec3(v: ArrayView1<'_, f64>, name: &str) -> PyResult<[f64; 3]> {
    if v.len() != 3 {
        return err(format!("{name} must hold 3 numbers"));
    }
    finite(v.iter().copied(), name)?;
    Ok([v[0], v[1], v[2]])
}

fn nonneg3(v: ArrayView1<'_, f64>, name: &str) -> PyResult<[f64; 3]> {
    let h = vec3(v, name)?;
    if h.iter().any(|&x| x < 0.0) {
        return err(format!("{name} must be non-negative"));
    }
    Ok(h)
}

/// Capsule rows [frame, ax, ay, az, bx, by, bz, radius] with the vs-base flags.
fn capsules(c: ArrayView2<'_, f64>, vs_base: &[bool], name: &str) -> PyResult<Vec<Body>> {
    if c.ncols() != 8 || c.nrows() != vs_base.len() {
        return err(format!(
            "{name} has shape {:?}, expected ({}, 8) to match caps_vs_base",
            c.shape(),
            vs_base.len()
        ));
    }
    finite(c.iter().copied(), name)?;
    c.outer_iter()
        .zip(vs_base)
        .map(|(r, &flag)| {
            if !(0.0..=6.0).contains(&r[0]) || r[0].fract() != 0.0 {
                return err(format!("{name}: capsule frame must be an integer in 0..=6"));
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
struct World {
    fixed: Vec<Obstacle>,
    objects: Vec<Obstacle>,
}

#[allow(clippy::too_many_arguments)]
fn world_from(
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

fn resolution_ok(r: f64) -> PyResult<f64> {
    if r.is_finite() && r > 0.0 {
        Ok(r)
    } else {
        err("resolution must be a positive length in m")
    }
}

fn result_dict<'py>(py: Python<'py>, v: &[Verdict], m: usize) -> PyResult<Bound<'py, PyDict>> {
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

/// The robot part of the motion collision checker (see `_core.pyi`).
#[pyclass(module = "tableclear._core", frozen)]
pub struct CollisionRobot {
    robot: Robot,
    vs_base: Vec<bool>,
}

#[pymethods]
impl CollisionRobot {
    #[new]
    #[pyo3(signature = (dh, caps_open, caps_vs_base, self_pairs, T_arm_basebox, base_half))]
    #[allow(non_snake_case)]
    fn new(
        dh: PyReadonlyArray1<'_, f64>,
        caps_open: PyReadonlyArray2<'_, f64>,
        caps_vs_base: PyReadonlyArray1<'_, bool>,
        self_pairs: PyReadonlyArray2<'_, i64>,
        T_arm_basebox: PyReadonlyArray2<'_, f64>,
        base_half: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Self> {
        let p = dh_from(&dh)?;
        let vs_base = caps_vs_base.as_slice()?.to_vec();
        let open = capsules(caps_open.as_array(), &vs_base, "caps_open")?;
        if open.len() > MAX_CAPSULES {
            return err(format!("at most {MAX_CAPSULES} capsules are supported"));
        }
        let sp = self_pairs.as_array();
        if sp.ncols() != 2 {
            return err("self_pairs must have shape (P, 2)");
        }
        let mut pairs = Vec::with_capacity(sp.nrows());
        for r in sp.outer_iter() {
            let (i, j) = (r[0], r[1]);
            let n = open.len() as i64;
            if !(0..n).contains(&i) || !(0..n).contains(&j) || i == j {
                return err(format!(
                    "self_pairs: ({i}, {j}) must be two different capsule indices in 0..{n}"
                ));
            }
            pairs.push((i as usize, j as usize));
        }
        Ok(CollisionRobot {
            robot: Robot {
                arm: ArmModel::Ur(p),
                open,
                self_pairs: pairs,
                t_arm_basebox: rigid(T_arm_basebox.as_array(), "T_arm_basebox")?,
                base_half: nonneg3(base_half.as_array(), "base_half")?,
            },
            vs_base,
        })
    }

    /// Number of capsules.
    #[getter]
    fn num_capsules(&self) -> usize {
        self.robot.open.len()
    }

    /// Checks whole picks (home -> pre -> grasp -> lift -> tray -> home); see `_core.pyi`.
    #[pyo3(signature = (home, T_world_arm, q_pre, q_grasp, q_lift, q_tray, caps_closed, skip,
                        payload_T_flange, payload_half, fixed_T, fixed_half, fixed_margin,
                        obj_T, obj_kind, obj_size, obj_margin, resolution=0.01, full=false))]
    #[allow(clippy::too_many_arguments, non_snake_case)]
    fn pick_collisions<'py>(
        &self,
        py: Python<'py>,
        home: PyReadonlyArray1<'py, f64>,
        T_world_arm: PyReadonlyArray3<'py, f64>,
        q_pre: PyReadonlyArray2<'py, f64>,
        q_grasp: PyReadonlyArray2<'py, f64>,
        q_lift: PyReadonlyArray2<'py, f64>,
        q_tray: PyReadonlyArray2<'py, f64>,
        caps_closed: PyReadonlyArray3<'py, f64>,
        skip: PyReadonlyArray1<'py, i64>,
        payload_T_flange: PyReadonlyArray3<'py, f64>,
        payload_half: PyReadonlyArray2<'py, f64>,
        fixed_T: PyReadonlyArray3<'py, f64>,
        fixed_half: PyReadonlyArray2<'py, f64>,
        fixed_margin: PyReadonlyArray1<'py, f64>,
        obj_T: PyReadonlyArray3<'py, f64>,
        obj_kind: PyReadonlyArray1<'py, u8>,
        obj_size: PyReadonlyArray2<'py, f64>,
        obj_margin: PyReadonlyArray1<'py, f64>,
        resolution: f64,
        full: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let res = resolution_ok(resolution)?;
        let w = world_from(
            &fixed_T,
            &fixed_half,
            &fixed_margin,
            &obj_T,
            &obj_kind,
            &obj_size,
            &obj_margin,
        )?;
        let h = home.as_slice()?;
        if h.len() != 6 {
            return err("home must hold 6 joint angles");
        }
        finite(h.iter().copied(), "home")?;
        let home = joints(h);
        let sk = skip.as_slice()?;
        let na = sk.len();
        let tw = rigids(T_world_arm.as_array(), na, "T_world_arm")?;
        let qp = rows6(q_pre.as_array(), na, "q_pre")?;
        let qg = rows6(q_grasp.as_array(), na, "q_grasp")?;
        let ql = rows6(q_lift.as_array(), na, "q_lift")?;
        let qt = rows6(q_tray.as_array(), na, "q_tray")?;
        let pt = rigids(payload_T_flange.as_array(), na, "payload_T_flange")?;
        let ph = payload_half.as_array();
        if ph.shape() != [na, 3] {
            return err(format!("payload_half must have shape ({na}, 3)"));
        }
        let cc = caps_closed.as_array();
        let nc = self.robot.open.len();
        if cc.shape() != [na, nc, 8] {
            return err(format!(
                "caps_closed has shape {:?}, expected ({na}, {nc}, 8)",
                cc.shape()
            ));
        }
        let nm = w.objects.len();
        let mut picks = Vec::with_capacity(na);
        for a in 0..na {
            let closed = capsules(
                cc.index_axis(numpy::ndarray::Axis(0), a),
                &self.vs_base,
                "caps_closed",
            )?;
            if closed
                .iter()
                .zip(&self.robot.open)
                .any(|(c, o)| c.frame != o.frame)
            {
                return err("caps_closed must put each capsule in the same frame as caps_open");
            }
            let skip = match sk[a] {
                -1 => None,
                s if (0..nm as i64).contains(&s) => Some(s as usize),
                s => return err(format!("skip[{a}] = {s} is neither -1 nor an object index")),
            };
            let half = nonneg3(ph.row(a), "payload_half")?;
            let payload = (half != [0.0; 3]).then_some(Payload {
                t_flange_box: pt[a],
                half,
            });
            picks.push(PickInput {
                t_world_arm: tw[a],
                home,
                q_pre: qp[a],
                q_grasp: qg[a],
                q_lift: ql[a],
                q_tray: qt[a],
                closed,
                skip,
                payload,
            });
        }
        let robot = &self.robot;
        let out = py.detach(|| {
            let scene = Scene {
                fixed: &w.fixed,
                objects: &w.objects,
            };
            check_picks(robot, &scene, &picks, res, full)
        });
        result_dict(py, &out, nm)
    }

    /// Checks straight joint segments at one arm base pose; see `_core.pyi`.
    #[pyo3(signature = (T_world_arm, segments, mode, caps_closed, payload_T_flange,
                        payload_half, fixed_T, fixed_half, fixed_margin, obj_T, obj_kind,
                        obj_size, obj_margin, resolution=0.01, full=false))]
    #[allow(clippy::too_many_arguments, non_snake_case)]
    fn segments_collisions<'py>(
        &self,
        py: Python<'py>,
        T_world_arm: PyReadonlyArray2<'py, f64>,
        segments: PyReadonlyArray3<'py, f64>,
        mode: PyReadonlyArray1<'py, u8>,
        caps_closed: PyReadonlyArray2<'py, f64>,
        payload_T_flange: PyReadonlyArray2<'py, f64>,
        payload_half: PyReadonlyArray1<'py, f64>,
        fixed_T: PyReadonlyArray3<'py, f64>,
        fixed_half: PyReadonlyArray2<'py, f64>,
        fixed_margin: PyReadonlyArray1<'py, f64>,
        obj_T: PyReadonlyArray3<'py, f64>,
        obj_kind: PyReadonlyArray1<'py, u8>,
        obj_size: PyReadonlyArray2<'py, f64>,
        obj_margin: PyReadonlyArray1<'py, f64>,
        resolution: f64,
        full: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let res = resolution_ok(resolution)?;
        let w = world_from(
            &fixed_T,
            &fixed_half,
            &fixed_margin,
            &obj_T,
            &obj_kind,
            &obj_size,
            &obj_margin,
        )?;
        let tw = rigid(T_world_arm.as_array(), "T_world_arm")?;
        let md = mode.as_slice()?;
        let ns = md.len();
        let sg = segments.as_array();
        if sg.shape() != [ns, 2, 6] {
            return err(format!(
                "segments has shape {:?}, expected ({ns}, 2, 6) to match mode",
                sg.shape()
            ));
        }
        finite(sg.iter().copied(), "segments")?;
        let closed = capsules(caps_closed.as_array(), &self.vs_base, "caps_closed")?;
        if closed
            .iter()
            .zip(&self.robot.open)
            .any(|(c, o)| c.frame != o.frame)
        {
            return err("caps_closed must put each capsule in the same frame as caps_open");
        }
        let half = nonneg3(payload_half.as_array(), "payload_half")?;
        let payload = Payload {
            t_flange_box: rigid(payload_T_flange.as_array(), "payload_T_flange")?,
            half,
        };
        let mut legs = Vec::with_capacity(ns);
        for (s, &m) in md.iter().enumerate() {
            let mode = match m {
                0 => LegMode::Open,
                1 => LegMode::Closed,
                2 => LegMode::Carrying,
                k => {
                    return err(format!(
                        "mode must be 0 (open), 1 (closed) or 2 (carrying), got {k}"
                    ))
                }
            };
            legs.push(Leg {
                qa: joints(&std::array::from_fn::<f64, 6, _>(|i| sg[[s, 0, i]])),
                qb: joints(&std::array::from_fn::<f64, 6, _>(|i| sg[[s, 1, i]])),
                mode,
            });
        }
        let robot = &self.robot;
        let nm = w.objects.len();
        let out = py.detach(|| {
            let scene = Scene {
                fixed: &w.fixed,
                objects: &w.objects,
            };
            check_segments(
                robot,
                &scene,
                &tw,
                &legs,
                &closed,
                Some(&payload),
                res,
                full,
            )
        });
        result_dict(py, &out, nm)
    }
}

/// Adds this module's class to `tableclear._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<CollisionRobot>()?;
    Ok(())
}
