//! Python values to core values, in one place: cells, paths, the collision model, time
//! limits and heuristics. Every conversion checks its input and says what is wrong.

use std::time::{Duration, Instant};

use paretoswarm_core as core;
use paretoswarm_core::collision::envelope::Envelope;
use paretoswarm_core::CollisionModel;

/// A cell as Python passes it: (x, y, z) grid indices.
pub type Xyz = (u32, u32, u32);

/// The envelope as Python passes it: (cell size xyz, radii xyz), metres.
pub type EnvelopeArg = ([f64; 3], [f64; 3]);

/// Flat index of a Python cell, checked against the grid.
pub fn cell_index(grid: &core::Grid, (x, y, z): Xyz) -> core::Result<core::CellIndex> {
    grid.checked_index([x, y, z])
}

/// A Python cell list as a core path.
pub fn path(grid: &core::Grid, cells: &[Xyz]) -> core::Result<core::Path> {
    cells.iter().map(|&c| cell_index(grid, c)).collect()
}

/// A core path as a Python cell list.
pub fn cells(grid: &core::Grid, path: &[core::CellIndex]) -> Vec<Xyz> {
    path.iter().map(|&i| grid.cell(i)).map(|[x, y, z]| (x, y, z)).collect()
}

/// The collision model called `name` on `grid`, with the envelope for "envelope".
pub fn collision(grid: &core::Grid, name: &str, envelope: Option<EnvelopeArg>) -> core::Result<CollisionModel> {
    let envelope = envelope.map(|(cell, radii)| Envelope::new(grid.dims(), cell, radii)).transpose()?;
    CollisionModel::named(name, if name == "envelope" { envelope } else { None })
}

/// The instant `seconds` from now; `None` (no limit) for `None` or infinity.
pub fn deadline(seconds: Option<f64>) -> core::Result<Option<Instant>> {
    match seconds {
        None => Ok(None),
        Some(s) if s.is_infinite() && s > 0.0 => Ok(None),
        Some(s) if s.is_finite() && s > 0.0 => Ok(Instant::now().checked_add(Duration::from_secs_f64(s.min(1e9)))),
        Some(s) => {
            Err(core::Error::InvalidInput(format!("the time limit must be a positive number of seconds, got {s}")))
        }
    }
}

/// The A* heuristic called `name`.
pub fn heuristic(name: &str) -> core::Result<core::Heuristic> {
    match name.to_ascii_lowercase().as_str() {
        "l1" | "manhattan" => Ok(core::Heuristic::L1),
        "l2" | "euclidean" => Ok(core::Heuristic::L2),
        other => Err(core::Error::InvalidInput(format!("unknown heuristic {other:?} (expected l1 or l2)"))),
    }
}
