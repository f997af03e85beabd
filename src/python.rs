//! PyO3 bindings: the `tableclear._core` extension module.

use numpy::ndarray::{Array3, ArrayView3};
use numpy::{
    IntoPyArray, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArray3, PyReadwriteArray2, PyReadwriteArray3,
};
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
    let t = targets.as_array();
    check_targets(&t)?;
    let n = t.shape()[0];
    // Borrow C-contiguous input as is; copy only arrays with other layouts.
    let copied: Vec<f64>;
    let flat: &[f64] = match targets.as_slice() {
        Ok(v) => v,
        Err(_) => {
            copied = t.iter().copied().collect();
            &copied
        }
    };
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

use crate::solver::dp::DpOptions;
use crate::solver::{self as seqr, Solution, SolveError};
use pyo3::types::PyDict;

/// A validated sequencing problem held on the Rust side (see `tableclear.planning`).
#[pyclass(module = "tableclear._core", frozen, name = "SolverProblem")]
struct SolverProblem(seqr::Problem);

#[pymethods]
impl SolverProblem {
    #[new]
    #[pyo3(signature = (num_objects, start_nav, nav, end_nav, action_object, action_base, action_cost, blockers_indptr = None, blockers_indices = None, capacity = None, action_load = None, dropoff_start_nav = None, dropoff_to_nav = None, dropoff_from_nav = None, dropoff_unload = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        num_objects: usize,
        start_nav: PyReadonlyArray1<'_, f64>,
        nav: PyReadonlyArray2<'_, f64>,
        end_nav: Option<PyReadonlyArray1<'_, f64>>,
        action_object: PyReadonlyArray1<'_, i64>,
        action_base: PyReadonlyArray1<'_, i64>,
        action_cost: PyReadonlyArray1<'_, f64>,
        blockers_indptr: Option<PyReadonlyArray1<'_, i64>>,
        blockers_indices: Option<PyReadonlyArray1<'_, i64>>,
        capacity: Option<i64>,
        action_load: Option<PyReadonlyArray1<'_, i64>>,
        dropoff_start_nav: Option<PyReadonlyArray1<'_, f64>>,
        dropoff_to_nav: Option<PyReadonlyArray2<'_, f64>>,
        dropoff_from_nav: Option<PyReadonlyArray2<'_, f64>>,
        dropoff_unload: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Self> {
        let nav = nav.as_array();
        let k = start_nav.len()?;
        if nav.shape() != [k, k] {
            return Err(PyValueError::new_err(format!(
                "nav has shape {:?}, expected ({k}, {k}) to match start_nav",
                nav.shape()
            )));
        }
        let (obj, base, cost) = (
            action_object.as_array(),
            action_base.as_array(),
            action_cost.as_array(),
        );
        if obj.len() != base.len() || obj.len() != cost.len() {
            return Err(PyValueError::new_err(
                "action_object, action_base and action_cost must have one entry per action",
            ));
        }
        let blockers = blockers_csr(obj.len(), blockers_indptr, blockers_indices)?;
        let loads = match action_load {
            None => vec![1u32; obj.len()],
            Some(l) => {
                let l = l.as_array();
                if l.len() != obj.len() {
                    return Err(PyValueError::new_err(format!(
                        "action_load has {} entries, expected one per action ({})",
                        l.len(),
                        obj.len()
                    )));
                }
                l.iter()
                    .enumerate()
                    .map(|(i, &w)| {
                        u32::try_from(w).map_err(|_| {
                            PyValueError::new_err(format!(
                                "actions[{i}].load = {w} must be an integer >= 1"
                            ))
                        })
                    })
                    .collect::<PyResult<Vec<u32>>>()?
            }
        };
        let capacity = capacity
            .map(|c| {
                u32::try_from(c).map_err(|_| {
                    PyValueError::new_err(format!(
                        "capacity = {c} must be an integer >= 1 (or None for an unlimited tray)"
                    ))
                })
            })
            .transpose()?;
        let dropoffs = dropoffs_from(
            k,
            dropoff_start_nav,
            dropoff_to_nav,
            dropoff_from_nav,
            dropoff_unload,
        )?;
        let mut actions = Vec::with_capacity(obj.len());
        for i in 0..obj.len() {
            let idx = |v: i64, what: &str| {
                usize::try_from(v).map_err(|_| {
                    PyValueError::new_err(format!("actions[{i}].{what} = {v} is negative"))
                })
            };
            actions.push(seqr::Action {
                object: idx(obj[i], "object")?,
                base: idx(base[i], "base")?,
                cost: cost[i],
                blockers: blockers.get(i).cloned().unwrap_or_default(),
                load: loads[i],
            });
        }
        let end = end_nav.map(|e| e.as_array().to_vec());
        seqr::Problem::new(
            num_objects,
            k,
            start_nav.as_array().to_vec(),
            nav.iter().copied().collect(),
            end,
            actions,
        )
        .and_then(|p| p.with_tray(seqr::Tray { capacity, dropoffs }))
        .map(SolverProblem)
        .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Capacity of the tray (None = unlimited).
    #[getter]
    fn capacity(&self) -> Option<u32> {
        self.0.tray.capacity
    }

    /// Number of drop-offs.
    #[getter]
    fn num_dropoffs(&self) -> usize {
        self.0.tray.dropoffs.len()
    }

    #[getter]
    fn num_objects(&self) -> usize {
        self.0.num_objects
    }

    #[getter]
    fn num_bases(&self) -> usize {
        self.0.num_bases
    }

    /// The objects some plan can grasp (the clearable closure), ascending.
    fn clearable(&self) -> Vec<usize> {
        let left = self.0.unclearable();
        (0..self.0.num_objects)
            .filter(|m| left.binary_search(m).is_err())
            .collect()
    }

    /// Cost of a sequence of action indices (checks that it is a plan), with the
    /// drop-off visits placed optimally.
    fn evaluate(&self, sequence: Vec<usize>) -> PyResult<f64> {
        self.0
            .evaluate(&sequence)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The optimal drop-off visits `[[after, dropoff], ...]` for a sequence, and its cost.
    fn place_dropoffs(&self, sequence: Vec<usize>) -> PyResult<(f64, Vec<[usize; 2]>)> {
        let (c, v) = self
            .0
            .evaluate_placed(&sequence)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok((c, v.into_iter().map(|(a, d)| [a, d]).collect()))
    }

    /// Cost of a sequence with explicit drop-off visits `[[after, dropoff], ...]`.
    fn evaluate_with(&self, sequence: Vec<usize>, unloads: Vec<(usize, usize)>) -> PyResult<f64> {
        self.0
            .evaluate_with(&sequence, &unloads)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

/// The drop-offs from their arrays: all four or none; `to`/`from` are (D, K).
fn dropoffs_from(
    k: usize,
    start: Option<PyReadonlyArray1<'_, f64>>,
    to: Option<PyReadonlyArray2<'_, f64>>,
    from: Option<PyReadonlyArray2<'_, f64>>,
    unload: Option<PyReadonlyArray1<'_, f64>>,
) -> PyResult<Vec<seqr::Dropoff>> {
    let (start, to, from, unload) = match (start, to, from, unload) {
        (None, None, None, None) => return Ok(Vec::new()),
        (Some(s), Some(t), Some(f), Some(u)) => (s, t, f, u),
        _ => {
            return Err(PyValueError::new_err(
                "dropoff_start_nav, dropoff_to_nav, dropoff_from_nav and dropoff_unload go \
                 together: give all four or none",
            ))
        }
    };
    let (start, to, from, unload) = (
        start.as_array(),
        to.as_array(),
        from.as_array(),
        unload.as_array(),
    );
    let d = start.len();
    for (name, shape) in [
        ("dropoff_to_nav", to.shape()),
        ("dropoff_from_nav", from.shape()),
    ] {
        if shape != [d, k] {
            return Err(PyValueError::new_err(format!(
                "{name} has shape {shape:?}, expected ({d}, {k}): one row of num_bases times \
                 per drop-off"
            )));
        }
    }
    if unload.len() != d {
        return Err(PyValueError::new_err(format!(
            "dropoff_unload has {} entries, expected one per drop-off ({d})",
            unload.len()
        )));
    }
    Ok((0..d)
        .map(|i| seqr::Dropoff {
            start_nav: start[i],
            to_nav: to.row(i).to_vec(),
            from_nav: from.row(i).to_vec(),
            unload: unload[i],
        })
        .collect())
}

/// Per-action blocker lists from CSR arrays: action i's blockers are
/// `indices[indptr[i]..indptr[i + 1]]`. Both absent: no blockers.
fn blockers_csr(
    actions: usize,
    indptr: Option<PyReadonlyArray1<'_, i64>>,
    indices: Option<PyReadonlyArray1<'_, i64>>,
) -> PyResult<Vec<Vec<usize>>> {
    let (ptr, idx) = match (indptr, indices) {
        (None, None) => return Ok(Vec::new()),
        (Some(p), Some(i)) => (p.as_array().to_vec(), i.as_array().to_vec()),
        _ => {
            return Err(PyValueError::new_err(
                "blockers_indptr and blockers_indices go together: give both or neither",
            ))
        }
    };
    if ptr.len() != actions + 1 || ptr.first() != Some(&0) {
        return Err(PyValueError::new_err(format!(
            "blockers_indptr has {} entries starting at {:?}, expected num_actions + 1 = {} \
             starting at 0",
            ptr.len(),
            ptr.first(),
            actions + 1
        )));
    }
    let mut out = Vec::with_capacity(actions);
    for i in 0..actions {
        let (lo, hi) = (ptr[i], ptr[i + 1]);
        if lo > hi || hi as usize > idx.len() || lo < 0 {
            return Err(PyValueError::new_err(format!(
                "blockers_indptr[{i}..{}] = {lo}..{hi} is not an ascending range within the \
                 {} blocker indices",
                i + 1,
                idx.len()
            )));
        }
        let list = idx[lo as usize..hi as usize]
            .iter()
            .enumerate()
            .map(|(j, &v)| {
                usize::try_from(v).map_err(|_| {
                    PyValueError::new_err(format!(
                        "actions[{i}].blockers[{j}] = {v} is negative; blockers are object \
                         indices"
                    ))
                })
            })
            .collect::<PyResult<Vec<usize>>>()?;
        out.push(list);
    }
    if ptr[actions] as usize != idx.len() {
        return Err(PyValueError::new_err(format!(
            "blockers_indptr ends at {}, but there are {} blocker indices",
            ptr[actions],
            idx.len()
        )));
    }
    Ok(out)
}

fn solution_dict<'py>(py: Python<'py>, s: &Solution) -> PyResult<Bound<'py, PyDict>> {
    let st = PyDict::new(py);
    let x = &s.stats;
    st.set_item("subsets", x.subsets)?;
    st.set_item("states", x.states)?;
    st.set_item("expanded", x.expanded)?;
    st.set_item("pruned", x.pruned)?;
    st.set_item("dominated", x.dominated)?;
    st.set_item("triangle_slack", x.triangle_slack)?;
    st.set_item("subset_bound", x.subset_bound)?;
    st.set_item("layers_done", x.layers_done)?;
    st.set_item("memory_bytes", x.memory_bytes)?;
    st.set_item("incumbent_cost", x.incumbent_cost)?;
    st.set_item("root_lower_bound", x.root_lower_bound)?;
    st.set_item("timed_out", x.timed_out)?;
    st.set_item("leaves", x.leaves)?;
    let d = PyDict::new(py);
    d.set_item("sequence", s.sequence.clone())?;
    let unloads: Vec<[usize; 2]> = s.unloads.iter().map(|&(a, b)| [a, b]).collect();
    d.set_item("unloads", unloads)?;
    d.set_item("cost", s.cost)?;
    d.set_item("optimal", s.optimal)?;
    d.set_item("lower_bound", s.lower_bound)?;
    d.set_item("stats", st)?;
    Ok(d)
}

fn solve_err(e: SolveError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Exact DP (see `src/solver/dp/mod.rs`); returns a dict with the action-index sequence.
#[pyfunction]
#[pyo3(signature = (problem, time_limit = None, memory_budget = seqr::dp::DEFAULT_MEMORY_BUDGET, cutoff = None, local_rounds = seqr::local::DEFAULT_ROUNDS, dominance = None, subset_bound = false))]
#[allow(clippy::too_many_arguments)]
fn solve_dp<'py>(
    py: Python<'py>,
    problem: PyRef<'py, SolverProblem>,
    time_limit: Option<f64>,
    memory_budget: u64,
    cutoff: Option<f64>,
    local_rounds: usize,
    dominance: Option<bool>,
    subset_bound: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let time_limit = match time_limit {
        Some(t) if !(t.is_finite() && t >= 0.0) => {
            return Err(PyValueError::new_err(format!(
                "time_limit = {t} must be a finite number of seconds >= 0"
            )))
        }
        t => t.map(std::time::Duration::from_secs_f64),
    };
    let opt = DpOptions {
        time_limit,
        memory_budget,
        cutoff,
        local_rounds,
        dominance,
        subset_bound,
    };
    let p = &problem.0;
    let s = py.detach(|| seqr::dp::solve(p, &opt)).map_err(solve_err)?;
    solution_dict(py, &s)
}

/// The paper's greedy baseline.
#[pyfunction]
fn solve_heuristic<'py>(
    py: Python<'py>,
    problem: PyRef<'py, SolverProblem>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &problem.0;
    let s = py.detach(|| seqr::heuristic::solve(p)).map_err(solve_err)?;
    solution_dict(py, &s)
}

/// The baseline improved by local search.
#[pyfunction]
fn solve_local<'py>(
    py: Python<'py>,
    problem: PyRef<'py, SolverProblem>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &problem.0;
    let s = py.detach(|| seqr::local::solve(p)).map_err(solve_err)?;
    solution_dict(py, &s)
}

/// Exhaustive enumeration (test oracle); refuses above `max_leaves` plans.
#[pyfunction]
#[pyo3(signature = (problem, max_leaves = 1e8))]
fn solve_brute<'py>(
    py: Python<'py>,
    problem: PyRef<'py, SolverProblem>,
    max_leaves: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &problem.0;
    let s = py
        .detach(|| seqr::brute::solve(p, max_leaves))
        .map_err(solve_err)?;
    solution_dict(py, &s)
}

/// Bytes the exact DP would allocate for this problem.
#[pyfunction]
fn dp_memory_estimate(problem: PyRef<'_, SolverProblem>) -> u64 {
    seqr::dp::memory_estimate(&problem.0)
}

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
    m.add_class::<SolverProblem>()?;
    m.add_function(wrap_pyfunction!(solve_dp, m)?)?;
    m.add_function(wrap_pyfunction!(solve_heuristic, m)?)?;
    m.add_function(wrap_pyfunction!(solve_local, m)?)?;
    m.add_function(wrap_pyfunction!(solve_brute, m)?)?;
    m.add_function(wrap_pyfunction!(dp_memory_estimate, m)?)?;
    m.add("DP_MAX_OBJECTS", seqr::dp::MAX_OBJECTS)?;
    crate::python_nav::register(m)?;
    crate::python_reach::register(m)?;
    crate::python_collision::register(m)?;
    Ok(())
}
