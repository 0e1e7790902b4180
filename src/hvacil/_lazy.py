"""Names of a package imported on first use, so that importing the package stays light."""

from __future__ import annotations

import importlib
from typing import Any, Callable, Mapping


def lazy_getattr(package: str, names: Mapping[str, str], namespace: dict[str, Any]) -> Callable[[str], Any]:
    """A module ``__getattr__`` that imports ``package.<names[name]>`` the first time ``name`` is asked for."""

    def __getattr__(name: str) -> Any:
        if name in names:
            value = getattr(importlib.import_module(f".{names[name]}", package), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__


#: The extra of ``pip install 'hvacil[extra]'`` that installs each optional dependency.
EXTRAS = {"torch": "train", "pyarrow": "parquet", "matplotlib": "plots", "onnx": "onnx", "onnxruntime": "onnx",
          "gymnasium": "gym", "fastapi": "serve", "uvicorn": "serve", "httpx": "serve", "dask": "dask",
          "distributed": "dask", "stable_baselines3": "rl", "pvlib": "solar",
          "hplib": "hplib"}


def require(module: str, purpose: str) -> Any:
    """Import ``module`` or raise :class:`~hvacil.errors.MissingDependencyError` naming the extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError:
        from .errors import MissingDependencyError

        top = module.split(".")[0]
        how = f"pip install 'hvacil[{EXTRAS[top]}]'" if top in EXTRAS else f"pip install {top}"  # else: a core one
        raise MissingDependencyError(f"{purpose} needs {top}, which is not installed: {how}") from None
