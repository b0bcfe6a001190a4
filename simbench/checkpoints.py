"""Loading model weights without executing code from the file.

Only two formats are read: safetensors (``.safetensors``, plain tensors by construction) and torch
files through ``torch.load(weights_only=True)``, which refuses pickled code. torch and safetensors
are imported only when a checkpoint is loaded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from simbench.errors import UserError

SAFETENSORS_SUFFIXES = (".safetensors",)
TORCH_SUFFIXES = (".pt", ".pth", ".bin", ".ckpt")


def load_state(path: str | Path) -> dict[str, Any]:
    """A state dict (name -> torch.Tensor) from a .safetensors or torch weights-only file.

    Raises UserError naming the file when it is missing, corrupt, of another format, or not a mapping
    of names to tensors.
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(f"checkpoint not found: {path}")
    suffix = path.suffix.lower()
    if suffix not in SAFETENSORS_SUFFIXES + TORCH_SUFFIXES:
        valid = ", ".join(SAFETENSORS_SUFFIXES + TORCH_SUFFIXES)
        raise UserError(f"checkpoint {path}: unsupported format '{suffix or '(none)'}'; expected one of {valid}")
    try:
        import torch
    except ImportError:
        raise UserError(f"checkpoint {path}: loading weights needs torch: pip install torch safetensors") from None
    if suffix in SAFETENSORS_SUFFIXES:
        try:
            from safetensors.torch import load_file
        except ImportError:
            raise UserError(f"checkpoint {path}: needs safetensors: pip install torch safetensors") from None
        try:
            state = load_file(str(path), device="cpu")
        except Exception as error:  # noqa: BLE001 - safetensors raises its own error types for bad files
            reason = f"{type(error).__name__}: {error}"
            raise UserError(f"checkpoint {path}: not a valid safetensors file ({reason})") from None
    else:
        try:
            state = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as error:  # noqa: BLE001 - pickle, zip and weights-only errors all mean a bad file
            message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
            raise UserError(
                f"checkpoint {path}: cannot be loaded as torch weights (weights_only=True): {message}"
            ) from None
    if not (isinstance(state, dict) and all(isinstance(k, str) and torch.is_tensor(v) for k, v in state.items())):
        raise UserError(f"checkpoint {path}: expected a mapping of parameter names to tensors (a state dict)")
    return state


def load_metadata(path: str | Path, key: str = "simbench") -> dict[str, Any]:
    """The JSON metadata simbench's trainers store in a .safetensors header (empty for other files)."""
    import json

    path = Path(path)
    if path.suffix.lower() not in SAFETENSORS_SUFFIXES:
        return {}
    from safetensors import safe_open

    try:
        with safe_open(str(path), "pt") as handle:
            return json.loads((handle.metadata() or {}).get(key, "{}"))
    except Exception as error:  # noqa: BLE001 - a header that does not parse is a corrupt file
        raise UserError(f"checkpoint {path}: unreadable safetensors header ({type(error).__name__}: {error})") from None
