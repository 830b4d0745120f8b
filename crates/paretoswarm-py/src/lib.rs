//! Thin PyO3 layer over paretoswarm-core: conversions, GIL release, and errors mapped to
//! the exception classes of `paretoswarm.errors`. No algorithm lives here.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};

use paretoswarm_core as core;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

mod pareto;

type Xyz = (u32, u32, u32);

/// Name of the `paretoswarm.errors` class for a core error.
fn error_class(err: &core::Error) -> &'static str {
    match err {
        core::Error::InvalidInput(_) => "InvalidInputError",
        core::Error::NoSolution(_) => "NoSolutionError",
        core::Error::LimitReached(_) => "LimitReachedError",
    }
}

/// Turn a core error into the matching `paretoswarm.errors` exception.
fn to_py_err(py: Python<'_>, err: core::Error) -> PyErr {
    let exception = py
        .import("paretoswarm.errors")
        .and_then(|m| m.getattr(error_class(&err)))
        .and_then(|cls| cls.call1((err.to_string(),)));
    match exception {
        Ok(value) => PyErr::from_value(value),
        Err(e) => e,
    }
}

/// Run core code without the GIL, turning a Rust panic into a Python RuntimeError
/// instead of letting it cross into Python as a PanicException.
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(|_| PyRuntimeError::new_err("internal error in paretoswarm-core (please report it with the input)"))
}

fn heuristic(name: &str) -> Result<core::Heuristic, core::Error> {
    match name.to_ascii_lowercase().as_str() {
        "l1" | "manhattan" => Ok(core::Heuristic::L1),
        "l2" | "euclidean" => Ok(core::Heuristic::L2),
        other => Err(core::Error::InvalidInput(format!("unknown heuristic {other:?} (expected l1 or l2)"))),
    }
}

/// An occupancy grid held by the core. `blocked` holds one byte per cell (non-zero =
/// obstacle) in x-fastest order, i.e. a numpy array of shape (nx, ny, nz) in Fortran order.
#[pyclass(name = "Grid", module = "paretoswarm._core", frozen)]
struct PyGrid {
    inner: core::Grid,
}

#[pymethods]
impl PyGrid {
    #[new]
    fn new(py: Python<'_>, dims: Xyz, blocked: &[u8]) -> PyResult<PyGrid> {
        let flags = blocked.iter().map(|&b| b != 0).collect();
        core::Grid::new([dims.0, dims.1, dims.2], flags).map(|inner| PyGrid { inner }).map_err(|e| to_py_err(py, e))
    }

    /// (nx, ny, nz) in cells.
    #[getter]
    fn dims(&self) -> Xyz {
        let [x, y, z] = self.inner.dims();
        (x, y, z)
    }

    /// Number of free cells.
    fn free_count(&self) -> usize {
        self.inner.free_count()
    }

    /// Connected components of the free cells: (labels as little-endian u32 bytes in flat
    /// order, 0xFFFFFFFF for obstacles; component sizes in cells).
    fn components<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyBytes>, Vec<u32>)> {
        let c = detached(py, || core::connected_components(&self.inner))?;
        let bytes: Vec<u8> = c.labels.iter().flat_map(|l| l.to_le_bytes()).collect();
        Ok((PyBytes::new(py, &bytes), c.sizes))
    }

    /// Candidate paths for each (start, goal) pair. Returns one entry per query, in order:
    /// a list of paths (each a list of (x, y, z) cells), or a tuple (error class, message).
    #[pyo3(signature = (queries, k=1, penalty=2.0, heuristic="l1", threads=None))]
    fn paths(
        &self,
        py: Python<'_>,
        queries: Vec<(Xyz, Xyz)>,
        k: usize,
        penalty: f64,
        heuristic: &str,
        threads: Option<usize>,
    ) -> PyResult<Vec<Py<PyAny>>> {
        let options =
            core::PathOptions { k, penalty, heuristic: self::heuristic(heuristic).map_err(|e| to_py_err(py, e))? };
        let grid = &self.inner;
        let mut flat = Vec::with_capacity(queries.len());
        for &(s, g) in &queries {
            let s = grid.checked_index([s.0, s.1, s.2]).map_err(|e| to_py_err(py, e))?;
            let g = grid.checked_index([g.0, g.1, g.2]).map_err(|e| to_py_err(py, e))?;
            flat.push((s, g));
        }
        let results = detached(py, || core::candidate_paths(grid, &flat, &options, threads))?;
        results
            .into_iter()
            .map(|r| match r {
                Ok(paths) => {
                    let cells: Vec<Vec<Xyz>> = paths
                        .iter()
                        .map(|p| p.iter().map(|&i| grid.cell(i)).map(|[x, y, z]| (x, y, z)).collect())
                        .collect();
                    Ok(cells.into_pyobject(py)?.into_any().unbind())
                }
                Err(e) => Ok((error_class(&e), e.to_string()).into_pyobject(py)?.into_any().unbind()),
            })
            .collect()
    }

    /// The seed's Figure 6-7 layers for robots on paths `a` and `b` (cell lists):
    /// obstacles, convexification additions, the monotone reference, critical events.
    #[pyo3(signature = (a, b, strict=false, envelope=None))]
    fn pair_figure(
        &self,
        py: Python<'_>,
        a: Vec<Xyz>,
        b: Vec<Xyz>,
        strict: bool,
        envelope: Option<([f64; 3], [f64; 3])>,
    ) -> PyResult<PairFigureOutput> {
        let grid = &self.inner;
        let flat = |path: &[Xyz]| -> Result<Vec<u32>, core::Error> {
            path.iter().map(|&(x, y, z)| grid.checked_index([x, y, z])).collect()
        };
        let (pa, pb) = (flat(&a).map_err(|e| to_py_err(py, e))?, flat(&b).map_err(|e| to_py_err(py, e))?);
        if pa.is_empty() || pb.is_empty() {
            return Err(to_py_err(py, core::Error::InvalidInput("both paths need at least one cell".into())));
        }
        let envelope = envelope
            .map(|(cell, radii)| core::collision::envelope::Envelope::new(grid.dims(), cell, radii))
            .transpose()
            .map_err(|e| to_py_err(py, e))?;
        let rule = if strict {
            core::coordination::solvers::StepRule::Strict
        } else {
            core::coordination::solvers::StepRule::Cell
        };
        let fig = detached(py, || core::coordination::pair_figure::pair_figure(&pa, &pb, rule, envelope.as_ref()))?
            .map_err(|e| to_py_err(py, e))?;
        Ok(PairFigureOutput {
            len_a: fig.len_a,
            len_b: fig.len_b,
            obstacles: fig.obstacles,
            convexified: fig.convexified,
            reference: fig.reference,
            critical: fig.critical,
        })
    }

    /// The blocked states of the dense coordination space of two or three robots on the
    /// given paths (cell lists), as index tuples — the seed's Figure 9 (n <= 3 only: the
    /// planner itself never builds a dense space).
    fn dense_space(&self, py: Python<'_>, paths: Vec<Vec<Xyz>>) -> PyResult<(Vec<u32>, Vec<Vec<u32>>)> {
        let grid = &self.inner;
        let mut flat = Vec::new();
        for path in &paths {
            let cells: Result<Vec<u32>, _> = path.iter().map(|&(x, y, z)| grid.checked_index([x, y, z])).collect();
            flat.push(cells.map_err(|e| to_py_err(py, e))?);
        }
        if !(2..=3).contains(&flat.len()) || flat.iter().any(|p| p.is_empty()) {
            return Err(to_py_err(py, core::Error::InvalidInput("a dense space takes 2 or 3 non-empty paths".into())));
        }
        let proj = core::coordination::projection::Projections::build(&flat);
        let dense = proj.dense().unwrap_or_default();
        let lens = proj.lens.clone();
        let mut blocked = Vec::new();
        for (k, _) in dense.iter().enumerate().filter(|(_, &b)| b) {
            let mut rest = k;
            let mut x = vec![0u32; lens.len()];
            for r in (0..lens.len()).rev() {
                x[r] = (rest % lens[r] as usize) as u32;
                rest /= lens[r] as usize;
            }
            blocked.push(x);
        }
        Ok((lens, blocked))
    }

    /// Choose one candidate path per robot and coordinate them (branch and bound over the
    /// combinations; see the core's `combinations` module). `candidates[r]` lists robot r's
    /// paths as cell lists. Time limit in seconds.
    // Python keyword arguments, each one option: a struct would only move them around.
    #[allow(clippy::too_many_arguments)]
    ///
    /// `progress`, if given, is called about every 0.1 s as progress(phase, evaluated,
    /// best_makespan_or_None, elapsed_s); a true return value stops the search (it then
    /// returns its best plan, as at the time limit). An exception it raises stops the search
    /// and is re-raised.
    ///
    /// `envelope`, if given as (cell_size xyz, radii xyz) in metres, selects the envelope
    /// collision model (and `strict` is ignored).
    #[pyo3(signature = (candidates, names, solver="auto", strict=false, time_limit=None, auto_budget=1_000_000, progress=None, envelope=None))]
    fn coordinate(
        &self,
        py: Python<'_>,
        candidates: Vec<Vec<Vec<Xyz>>>,
        names: Vec<String>,
        solver: &str,
        strict: bool,
        time_limit: Option<f64>,
        auto_budget: u64,
        progress: Option<Py<PyAny>>,
        envelope: Option<([f64; 3], [f64; 3])>,
    ) -> PyResult<PlanOutput> {
        let grid = &self.inner;
        let mut flat: Vec<Vec<core::Path>> = Vec::with_capacity(candidates.len());
        for cands in &candidates {
            let mut paths = Vec::with_capacity(cands.len());
            for path in cands {
                let cells: Result<Vec<_>, _> = path.iter().map(|&(x, y, z)| grid.checked_index([x, y, z])).collect();
                paths.push(cells.map_err(|e| to_py_err(py, e))?);
            }
            flat.push(paths);
        }
        let deadline = time_limit.map(|s| std::time::Instant::now() + std::time::Duration::from_secs_f64(s.max(0.0)));
        let rule = if strict {
            core::coordination::solvers::StepRule::Strict
        } else {
            core::coordination::solvers::StepRule::Cell
        };
        let envelope = envelope
            .map(|(cell, radii)| core::collision::envelope::Envelope::new(grid.dims(), cell, radii))
            .transpose()
            .map_err(|e| to_py_err(py, e))?;
        let raised: Arc<Mutex<Option<PyErr>>> = Arc::new(Mutex::new(None));
        let options = core::coordination::combinations::PlanOptions {
            solver: solver_kind(solver).map_err(|e| to_py_err(py, e))?,
            solve: core::coordination::solvers::SolveOptions {
                rule,
                deadline,
                ..core::coordination::solvers::SolveOptions::default()
            },
            auto_budget,
            names,
            progress: progress.map(|callback| progress_sink(callback, raised.clone())),
            envelope,
            ..core::coordination::combinations::PlanOptions::default()
        };
        let result = detached(py, || core::coordination::combinations::plan_combinations(&flat, &options))?;
        if let Some(err) = raised.lock().ok().and_then(|mut e| e.take()) {
            return Err(err);
        }
        let result = result.map_err(|e| to_py_err(py, e))?;
        let c = &result.coordination;
        let s = &result.stats;
        let lens: Vec<u32> = result.choice.iter().enumerate().map(|(r, &k)| flat[r][k].len() as u32).collect();
        let costs = core::coordination::schedule::costs(c, &lens);
        Ok(PlanOutput {
            choice: result.choice.clone(),
            schedules: (0..flat.len()).map(|r| core::coordination::schedule::robot_schedule(c, r)).collect(),
            arrivals: costs.arrivals,
            makespan: costs.makespan,
            sum_of_costs: costs.sum_of_costs,
            solver: c.stats.solver.to_string(),
            solvers_used: s.solvers_used.iter().map(|x| x.to_string()).collect(),
            expanded: c.stats.expanded,
            generated: c.stats.generated,
            backtracks: c.stats.backtracks,
            groups: c.stats.groups,
            combinations_total: s.total,
            combinations_evaluated: s.evaluated,
            combinations_pruned: s.pruned,
            pair_searches: s.pair_searches,
            lower_bound_all_combinations: s.lower_bound,
            proven_optimal: s.proven_optimal,
            first_plan_s: s.first_plan_s,
        })
    }
}

/// The layers of one pair's coordination space (see the core's `pair_figure`).
#[derive(IntoPyObject)]
struct PairFigureOutput {
    len_a: u32,
    len_b: u32,
    obstacles: Vec<(u32, u32)>,
    convexified: Vec<(u32, u32)>,
    reference: Vec<(u32, u32)>,
    critical: Vec<(u32, u32)>,
}

/// A progress sink that calls the Python `callback`; an exception it raises is kept in
/// `raised` and stops the search.
fn progress_sink(
    callback: Py<PyAny>,
    raised: Arc<Mutex<Option<PyErr>>>,
) -> core::coordination::combinations::ProgressSink {
    core::coordination::combinations::ProgressSink(Arc::new(move |p: &core::coordination::combinations::Progress| {
        Python::attach(|py| match callback.call1(py, (p.phase, p.evaluated, p.best, p.elapsed_s)) {
            Ok(value) => value.is_truthy(py).unwrap_or(true),
            Err(err) => {
                if let Ok(mut slot) = raised.lock() {
                    slot.get_or_insert(err);
                }
                true
            }
        })
    }))
}

/// The result of `Grid.coordinate`, as plain Python data.
#[derive(IntoPyObject)]
struct PlanOutput {
    /// Chosen candidate index per robot.
    choice: Vec<usize>,
    /// Per robot, its path index at each time step 0..=makespan.
    schedules: Vec<Vec<u32>>,
    /// Per robot, the first time from which it stays at the end of its path.
    arrivals: Vec<usize>,
    makespan: usize,
    sum_of_costs: usize,
    solver: String,
    solvers_used: Vec<String>,
    expanded: u64,
    generated: u64,
    backtracks: u64,
    groups: usize,
    combinations_total: f64,
    combinations_evaluated: u64,
    combinations_pruned: f64,
    pair_searches: u64,
    lower_bound_all_combinations: usize,
    proven_optimal: bool,
    /// Seconds from the start of the combination search to its first plan.
    first_plan_s: f64,
}

fn solver_kind(name: &str) -> Result<core::coordination::combinations::SolverKind, core::Error> {
    use core::coordination::combinations::SolverKind;
    match name {
        "exact" => Ok(SolverKind::Exact),
        "lg" => Ok(SolverKind::Lg),
        "lg2" => Ok(SolverKind::Lg2),
        "pp" => Ok(SolverKind::Pp),
        "auto" => Ok(SolverKind::Auto),
        other => {
            Err(core::Error::InvalidInput(format!("unknown solver {other:?} (expected auto, exact, lg, lg2 or pp)")))
        }
    }
}

/// Grid <-> world transform held by the core (metres; a cell's centre is
/// origin + index * cell_size).
#[pyclass(name = "WorldTransform", module = "paretoswarm._core", frozen)]
struct PyTransform {
    inner: core::WorldTransform,
}

#[pymethods]
impl PyTransform {
    #[new]
    fn new(py: Python<'_>, cell_size: [f64; 3], origin: [f64; 3]) -> PyResult<PyTransform> {
        core::WorldTransform::new(cell_size, origin).map(|inner| PyTransform { inner }).map_err(|e| to_py_err(py, e))
    }

    /// The seed's room convention (see the core's `WorldTransform::from_room`).
    #[staticmethod]
    fn from_room(py: Python<'_>, dims: Xyz, room_xy: [f64; 2], z_range: [f64; 2]) -> PyResult<PyTransform> {
        core::WorldTransform::from_room([dims.0, dims.1, dims.2], room_xy, z_range)
            .map(|inner| PyTransform { inner })
            .map_err(|e| to_py_err(py, e))
    }

    #[getter]
    fn cell_size(&self) -> [f64; 3] {
        self.inner.cell_size
    }

    #[getter]
    fn origin(&self) -> [f64; 3] {
        self.inner.origin
    }

    /// Centres (metres) of the given cells.
    fn to_world(&self, cells: Vec<[u32; 3]>) -> Vec<[f64; 3]> {
        cells.into_iter().map(|c| self.inner.to_world(c)).collect()
    }

    /// Nearest cells (signed, unchecked against bounds) of the given points (metres).
    fn to_cell(&self, points: Vec<[f64; 3]>) -> Vec<[i64; 3]> {
        points.into_iter().map(|p| self.inner.to_cell(p)).collect()
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGrid>()?;
    m.add_class::<PyTransform>()?;
    pareto::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
