//! PyO3 bindings of the motion collision checker (`collision/`), registered by `python.rs`.

use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::collision::{
    check_picks, check_segments, joints, ArmModel, Leg, LegMode, Payload, PickInput, Robot, Scene,
    MAX_CAPSULES,
};
use crate::python::dh_from;

pub(crate) mod args;

use args::{
    capsules, err, finite, link_chain_from, nonneg3, resolution_ok, result_dict, rigid, rigids,
    rows, shape, world_from,
};

/// The robot part of the motion collision checker (see `_core.pyi`).
#[pyclass(module = "tableclear._core", frozen)]
pub struct CollisionRobot {
    robot: Robot,
    vs_base: Vec<bool>,
}

impl CollisionRobot {
    /// The robot of `arm` with its capsules, self pairs and mobile base box.
    fn build(
        arm: ArmModel,
        caps_open: &PyReadonlyArray2<'_, f64>,
        caps_vs_base: &PyReadonlyArray1<'_, bool>,
        self_pairs: &PyReadonlyArray2<'_, i64>,
        t_arm_basebox: &PyReadonlyArray2<'_, f64>,
        base_half: &PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Self> {
        let vs_base = caps_vs_base.as_slice()?.to_vec();
        let open = capsules(caps_open.as_array(), &vs_base, arm.dof(), "caps_open")?;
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
                arm,
                open,
                self_pairs: pairs,
                t_arm_basebox: rigid(t_arm_basebox.as_array(), "T_arm_basebox")?,
                base_half: nonneg3(base_half.as_array(), "base_half")?,
            },
            vs_base,
        })
    }

    fn dof(&self) -> usize {
        self.robot.arm.dof()
    }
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
        Self::build(
            ArmModel::Ur(dh_from(&dh)?),
            &caps_open,
            &caps_vs_base,
            &self_pairs,
            &T_arm_basebox,
            &base_half,
        )
    }

    /// The robot of a URDF serial chain of 6 or 7 joints; see `_core.pyi`.
    #[staticmethod]
    #[pyo3(signature = (origins, axes, prismatic, tip, caps_open, caps_vs_base, self_pairs,
                        T_arm_basebox, base_half))]
    #[allow(clippy::too_many_arguments, non_snake_case)]
    fn from_chain(
        origins: PyReadonlyArray3<'_, f64>,
        axes: PyReadonlyArray2<'_, f64>,
        prismatic: PyReadonlyArray1<'_, bool>,
        tip: PyReadonlyArray2<'_, f64>,
        caps_open: PyReadonlyArray2<'_, f64>,
        caps_vs_base: PyReadonlyArray1<'_, bool>,
        self_pairs: PyReadonlyArray2<'_, i64>,
        T_arm_basebox: PyReadonlyArray2<'_, f64>,
        base_half: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Self> {
        let chain = link_chain_from(&origins, &axes, &prismatic, &tip)?;
        Self::build(
            ArmModel::Chain(chain),
            &caps_open,
            &caps_vs_base,
            &self_pairs,
            &T_arm_basebox,
            &base_half,
        )
    }

    /// Number of joints of the arm (6 for the UR constructor).
    #[getter]
    fn num_joints(&self) -> usize {
        self.dof()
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
        let dof = self.dof();
        let h = home.as_slice()?;
        if h.len() != dof {
            return err(format!(
                "home has shape ({},), expected ({dof},): one value per joint",
                h.len()
            ));
        }
        finite(h.iter().copied(), "home")?;
        let home = joints(h);
        let sk = skip.as_slice()?;
        let na = sk.len();
        let tw = rigids(T_world_arm.as_array(), na, "T_world_arm")?;
        let qp = rows(q_pre.as_array(), na, dof, "q_pre")?;
        let qg = rows(q_grasp.as_array(), na, dof, "q_grasp")?;
        let ql = rows(q_lift.as_array(), na, dof, "q_lift")?;
        let qt = rows(q_tray.as_array(), na, dof, "q_tray")?;
        let pt = rigids(payload_T_flange.as_array(), na, "payload_T_flange")?;
        let ph = payload_half.as_array();
        if ph.shape() != [na, 3] {
            return err(format!("payload_half must have shape ({na}, 3)"));
        }
        let cc = caps_closed.as_array();
        let nc = self.robot.open.len();
        if cc.shape() != [na, nc, 8] {
            return err(format!(
                "caps_closed has shape {}, expected ({na}, {nc}, 8)",
                shape(cc.shape())
            ));
        }
        let nm = w.objects.len();
        let mut picks = Vec::with_capacity(na);
        for a in 0..na {
            let closed = capsules(
                cc.index_axis(numpy::ndarray::Axis(0), a),
                &self.vs_base,
                dof,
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
        let dof = self.dof();
        if sg.shape() != [ns, 2, dof] {
            return err(format!(
                "segments has shape {}, expected ({ns}, 2, {dof}) to match mode",
                shape(sg.shape())
            ));
        }
        finite(sg.iter().copied(), "segments")?;
        let closed = capsules(caps_closed.as_array(), &self.vs_base, dof, "caps_closed")?;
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
                qa: joints(&(0..dof).map(|i| sg[[s, 0, i]]).collect::<Vec<_>>()),
                qb: joints(&(0..dof).map(|i| sg[[s, 1, i]]).collect::<Vec<_>>()),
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
