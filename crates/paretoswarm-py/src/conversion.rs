//! Python values to core values and back, in one place (as polars' `conversion` module):
//! cells, paths, grid dimensions, the collision model, heuristics, stops and progress
//! callbacks. Every conversion checks its input and fails with an `InvalidInputError`
//! that says what is wrong, so that no value can reach the core unchecked.

use std::sync::{Arc, Mutex};

use paretoswarm_core as core;
use paretoswarm_core::collision::envelope::Envelope;
use paretoswarm_core::CollisionModel;
use pyo3::prelude::*;

use crate::error::{invalid, BindingError, BindingResult};
use crate::stop::PyStop;

/// A cell as Python passes it: three integers (x, y, z). Any integers: the range is checked
/// against the grid, so that a negative or huge one is an `InvalidInputError` too.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cell(pub [i64; 3]);

impl<'a, 'py> FromPyObject<'a, 'py> for Cell {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Cell> {
        match obj.extract::<(i64, i64, i64)>() {
            Ok((x, y, z)) => Ok(Cell([x, y, z])),
            Err(_) => Err(invalid(format!("a cell is three integers (x, y, z), got {}", shown(&obj))).into()),
        }
    }
}

/// A cell as Python gets it back.
pub type Xyz = (u32, u32, u32);

/// Non-negative whole numbers (counts, budgets, seeds): a negative or huge number is an
/// `InvalidInputError`, not an OverflowError.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Count(pub u64);

impl<'a, 'py> FromPyObject<'a, 'py> for Count {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Count> {
        match obj.extract::<u64>() {
            Ok(n) => Ok(Count(n)),
            Err(_) => Err(invalid(format!("expected a whole number from 0 to 2^64 − 1, got {}", shown(&obj))).into()),
        }
    }
}

impl Count {
    /// As a `usize` (64-bit platforms: the same range).
    pub fn get(self) -> usize {
        usize::try_from(self.0).unwrap_or(usize::MAX)
    }
}

/// `repr(obj)`, shortened for a one-line message.
fn shown(obj: &Borrowed<'_, '_, PyAny>) -> String {
    let text = obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "an object without repr".into());
    if text.chars().count() > 60 {
        format!("{}…", text.chars().take(60).collect::<String>())
    } else {
        text
    }
}

/// Grid dimensions (nx, ny, nz): each at least 1, at most 2^32 − 1 cells in all (cells are
/// u32 indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims(pub [u32; 3]);

impl<'a, 'py> FromPyObject<'a, 'py> for Dims {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Dims> {
        let Cell(d) = obj.extract::<Cell>().map_err(|_| {
            PyErr::from(invalid(format!("grid dimensions are three integers (nx, ny, nz), got {}", shown(&obj))))
        })?;
        Ok(Dims::new(d)?)
    }
}

impl Dims {
    /// Checked dimensions.
    pub fn new(d: [i64; 3]) -> BindingResult<Dims> {
        if d.iter().any(|&n| n < 1 || n > u32::MAX as i64) {
            return Err(invalid(format!("grid dimensions must be positive, got {d:?}")));
        }
        let cells = d.iter().map(|&n| n as u128).product::<u128>();
        if cells > u32::MAX as u128 {
            return Err(invalid(format!("a grid of {cells} cells is too large (at most {})", u32::MAX)));
        }
        Ok(Dims(d.map(|n| n as u32)))
    }

    /// The dimensions of `grid`.
    pub fn of(grid: &core::Grid) -> Dims {
        Dims(grid.dims())
    }

    /// Flat index of `cell`, checked against the dimensions.
    pub fn index(self, Cell(c): Cell) -> BindingResult<core::CellIndex> {
        let [nx, ny, nz] = self.0;
        if (0..3).any(|k| c[k] < 0 || c[k] >= self.0[k] as i64) {
            return Err(invalid(format!(
                "cell ({}, {}, {}) is outside the grid of {nx} x {ny} x {nz} cells",
                c[0], c[1], c[2]
            )));
        }
        Ok(c[0] as u32 + nx * (c[1] as u32 + ny * c[2] as u32))
    }

    /// The (x, y, z) of a flat index.
    pub fn xyz(self, i: core::CellIndex) -> Xyz {
        let [nx, ny, _] = self.0;
        (i % nx, (i / nx) % ny, i / (nx * ny))
    }

    /// [`Dims::index`] with `what` (e.g. "robot 2: start") before the message.
    pub fn at(self, cell: Cell, what: &str) -> BindingResult<core::CellIndex> {
        self.index(cell).map_err(|e| context(what, e))
    }

    /// A path of cells as flat indices; `what` names it in the message (e.g. "robot 2").
    pub fn path(self, cells: &[Cell], what: &str) -> BindingResult<core::Path> {
        cells.iter().map(|&c| self.at(c, what)).collect()
    }

    /// Each robot's paths (candidates) as flat indices.
    pub fn candidates(self, candidates: &[Vec<Vec<Cell>>]) -> BindingResult<Vec<Vec<core::Path>>> {
        candidates
            .iter()
            .enumerate()
            .map(|(r, cands)| cands.iter().map(|p| self.path(p, &format!("robot {r}"))).collect())
            .collect()
    }

    /// Flat indices as cells.
    pub fn cells_of(self, path: &[core::CellIndex]) -> Vec<Xyz> {
        path.iter().map(|&i| self.xyz(i)).collect()
    }
}

/// Paths of cells on `grid` that a robot can follow (see [`core::Grid::check_walk`]);
/// `what(k)` names path k in a message.
pub fn walks(grid: &core::Grid, paths: &[Vec<Cell>], what: impl Fn(usize) -> String) -> BindingResult<Vec<core::Path>> {
    let dims = Dims::of(grid);
    paths
        .iter()
        .enumerate()
        .map(|(k, cells)| {
            let path = dims.path(cells, &what(k))?;
            grid.check_walk(&path).map_err(|e| context(&what(k), e.into()))?;
            Ok(path)
        })
        .collect()
}

/// `err` with `what: ` before its message.
fn context(what: &str, err: BindingError) -> BindingError {
    match err {
        BindingError::Core(core::Error::InvalidInput(m)) => invalid(format!("{what}: {m}")),
        other => other,
    }
}

/// An error unless `items` has one entry per robot.
pub fn per_robot<T>(items: &[T], robots: usize, what: &str) -> BindingResult<()> {
    if items.len() == robots {
        Ok(())
    } else {
        Err(invalid(format!("{} {what} for {robots} robots (one per robot)", items.len())))
    }
}

/// The envelope as Python passes it: (cell size xyz, radii xyz), metres.
pub type EnvelopeArg = ([f64; 3], [f64; 3]);

/// The collision model called `name` on a grid of `dims`, with the envelope for "envelope".
pub fn collision(dims: Dims, name: &str, envelope: Option<EnvelopeArg>) -> BindingResult<CollisionModel> {
    let envelope = envelope.map(|(cell, radii)| Envelope::new(dims.0, cell, radii)).transpose()?;
    Ok(CollisionModel::named(name, envelope)?)
}

/// The A* heuristic called `name`.
pub fn heuristic(name: &str) -> BindingResult<core::Heuristic> {
    match name.to_ascii_lowercase().as_str() {
        "l1" | "manhattan" => Ok(core::Heuristic::L1),
        "l2" | "euclidean" => Ok(core::Heuristic::L2),
        other => Err(invalid(format!("unknown heuristic {other:?} (expected l1 or l2)"))),
    }
}

/// The core stop of an optional Python `Stop` (none: no limit).
pub fn stop(stop: Option<&PyStop>) -> core::Stop {
    stop.map(|s| s.inner.clone()).unwrap_or_default()
}

/// A Python progress callable, called from the core with the GIL taken back: a truthy
/// return asks the core to stop; an exception it raises is kept, stops the core too, and
/// is raised once the core has returned ([`Progress::reraise`]).
#[derive(Clone)]
pub struct Progress {
    callback: Arc<Py<PyAny>>,
    raised: Arc<Mutex<Option<PyErr>>>,
}

impl Progress {
    pub fn new(callback: Py<PyAny>) -> Progress {
        Progress { callback: Arc::new(callback), raised: Arc::new(Mutex::new(None)) }
    }

    /// Call the callback with `args`; true when the core is to stop.
    pub fn call<A>(&self, args: A) -> bool
    where
        A: for<'py> pyo3::call::PyCallArgs<'py>,
    {
        Python::attach(|py| match self.callback.call1(py, args) {
            Ok(value) => value.is_truthy(py).unwrap_or(true),
            Err(err) => {
                if let Ok(mut slot) = self.raised.lock() {
                    slot.get_or_insert(err);
                }
                true
            }
        })
    }

    /// The callback's exception, if it raised one.
    pub fn reraise(progress: Option<&Progress>) -> BindingResult<()> {
        match progress.and_then(|p| p.raised.lock().ok().and_then(|mut e| e.take())) {
            Some(err) => Err(err.into()),
            None => Ok(()),
        }
    }
}

/// Worker threads a call may ask for at most (a pool of them is built per call).
pub const MAX_THREADS: usize = 1024;

/// A thread count: None (all cores) or 1 to [`MAX_THREADS`].
pub fn threads(threads: Option<Count>) -> BindingResult<Option<usize>> {
    match threads {
        Some(Count(n)) if n == 0 || n > MAX_THREADS as u64 => {
            Err(invalid(format!("threads must be between 1 and {MAX_THREADS}, got {n}")))
        }
        other => Ok(other.map(Count::get)),
    }
}
