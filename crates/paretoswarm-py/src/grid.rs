//! The occupancy grid as a Python object (data only: planning is done by module functions).

use paretoswarm_core as core;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::conversion::{Dims, Xyz};
use crate::error::{enter, BindingResult};

/// An occupancy grid held by the core. `blocked` holds one byte per cell (non-zero =
/// obstacle) in x-fastest order, i.e. a numpy array of shape (nx, ny, nz) in Fortran order.
#[pyclass(name = "Grid", module = "paretoswarm._core", frozen)]
pub struct PyGrid {
    pub inner: core::Grid,
}

#[pymethods]
impl PyGrid {
    #[new]
    fn new(dims: Dims, blocked: &[u8]) -> BindingResult<PyGrid> {
        let flags = blocked.iter().map(|&b| b != 0).collect();
        Ok(PyGrid { inner: core::Grid::new(dims.0, flags)? })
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
    fn components<'py>(&self, py: Python<'py>) -> BindingResult<(Bound<'py, PyBytes>, Vec<u32>)> {
        let c = enter(py, || Ok(core::connected_components(&self.inner)))?;
        let bytes: Vec<u8> = c.labels.iter().flat_map(|l| l.to_le_bytes()).collect();
        Ok((PyBytes::new(py, &bytes), c.sizes))
    }
}
