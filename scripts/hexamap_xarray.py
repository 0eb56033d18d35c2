"""A hexamap map.h5 as a gridded xarray Dataset, in one call.

    import sys; sys.path.insert(0, "scripts")        # from the repository's root
    from hexamap_xarray import open_map
    ds = open_map("output/paper-slice/map.h5")
    ds["cond"].sel(y=0).plot()                       # a slice, on its own axes

A grid map's datasets are one row a pose, in grid order (the last axis fastest); this
reshapes every one to the grid's axes (`grid_axes`, sizes `grid_shape`), with the axis
values (`grid_axis_<axis>_<unit>` attributes) as coordinates. Flags and counts that do not
exist (`_FillValue`, e.g. `in_band` of an unreachable pose) become NaN, text columns are
str, each variable keeps its `units`, and the file's attributes are the Dataset's. A map
of another sampler (random, sobol, path, list) has one dimension, `row`.

Needs h5py, numpy and xarray (scripts/setup.sh installs them). Not a hexamap command:
a reader for the files it writes, tested by the suite (tests/it/hdf5.rs).
"""

import h5py
import numpy as np
import xarray as xr


def _text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def _axis_values(attrs, axis):
    """The values along grid axis `axis` and their unit, from its attribute."""
    for unit in ("mm", "deg"):
        key = f"grid_axis_{axis}_{unit}"
        if key in attrs:
            return np.asarray(attrs[key], dtype=float), unit
    raise KeyError(f"map.h5 has no grid_axis_{axis}_mm or _deg attribute")


def _column(dataset):
    """A dataset's values as numpy: text as str, absent flags and counts as NaN."""
    values = dataset[()]
    if values.dtype.kind == "S":
        return np.char.decode(values, "ascii")
    fill = dataset.attrs.get("_FillValue")
    if fill is not None:
        missing = values == fill
        values = values.astype(float)
        values[missing] = np.nan
    return values


def open_map(path):
    """The map at `path` (a map.h5) as an xarray.Dataset."""
    with h5py.File(path, "r", locking=False) as f:
        attrs = {key: f.attrs[key] for key in f.attrs}
        if "grid_shape" in f.attrs and "grid_axes" in f.attrs:
            axes = [_text(a) for a in f.attrs["grid_axes"]]
            shape = tuple(int(n) for n in f.attrs["grid_shape"])
            coords = {}
            for axis in axes:
                values, unit = _axis_values(f.attrs, axis)
                coords[axis] = (axis, values, {"units": unit})
        else:
            axes, shape, coords = ["row"], None, {}
        variables = {}
        for name, dataset in f.items():
            values = _column(dataset)
            if shape is not None:
                values = values.reshape(shape)
            units = _text(dataset.attrs.get("units", ""))
            variables[name] = (axes, values, {"units": units})
    return xr.Dataset(variables, coords=coords, attrs=attrs)
