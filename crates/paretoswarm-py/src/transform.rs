//! Grid <-> world transform as a Python object.

use paretoswarm_core as core;
use pyo3::prelude::*;

use crate::conversion::Dims;
use crate::error::BindingResult;

/// Grid <-> world transform held by the core (metres; a cell's centre is
/// origin + index * cell_size).
#[pyclass(name = "WorldTransform", module = "paretoswarm._core", frozen)]
pub struct PyTransform {
    inner: core::WorldTransform,
}

#[pymethods]
impl PyTransform {
    #[new]
    fn new(cell_size: [f64; 3], origin: [f64; 3]) -> BindingResult<PyTransform> {
        Ok(PyTransform { inner: core::WorldTransform::new(cell_size, origin)? })
    }

    /// The seed's room convention (see the core's `WorldTransform::from_room`).
    #[staticmethod]
    fn from_room(dims: Dims, room_xy: [f64; 2], z_range: [f64; 2]) -> BindingResult<PyTransform> {
        Ok(PyTransform { inner: core::WorldTransform::from_room(dims.0, room_xy, z_range)? })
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
