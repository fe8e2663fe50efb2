"""A linear policy written as an ONNX model, for runtimes that take ONNX.

:func:`save_onnx` writes :class:`~wmr_mj.control.policy.LinearPolicy` as the graph
``Clip(MatMul((obs - mean) / std, W^T), -1, 1)`` over a float32 input ``obs`` of shape
``(N, 14)`` with the output ``action`` ``(N, 2)``, and the policy's ``residual`` and
``base_params`` as model metadata: the ``.onnx`` form the ``policy`` controller loads. The
protocol buffer is encoded here (a few message types of ``onnx.proto``, opset 13), so no
``onnx`` package is needed; onnxruntime reads it. In float32 its actions agree with the
``.npz`` policy's to about 1e-6.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .policy import LinearPolicy
from .policy_input import SIZE

_FLOAT = 1  # TensorProto.FLOAT
_IR_VERSION = 8
_OPSET = 13


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        byte, n = n & 0x7F, n >> 7
        out.append(byte | (0x80 if n else 0))
        if not n:
            return bytes(out)


def _key(field: int, wire: int) -> bytes:
    return _varint(field << 3 | wire)


def _int(field: int, n: int) -> bytes:
    return _key(field, 0) + _varint(n)


def _bytes(field: int, data: bytes) -> bytes:
    return _key(field, 2) + _varint(len(data)) + data


def _str(field: int, text: str) -> bytes:
    return _bytes(field, text.encode("utf-8"))


def _tensor(name: str, values: np.ndarray) -> bytes:
    arr = np.ascontiguousarray(values, dtype="<f4")
    dims = b"".join(_int(1, d) for d in arr.shape)
    return dims + _int(2, _FLOAT) + _str(8, name) + _bytes(9, arr.tobytes())


def _value_info(name: str, dims: tuple[int | str, ...]) -> bytes:
    shape = b"".join(_bytes(1, _str(2, d) if isinstance(d, str) else _int(1, d)) for d in dims)
    tensor_type = _int(1, _FLOAT) + _bytes(2, shape)
    return _str(1, name) + _bytes(2, _bytes(1, tensor_type))


def _node(op: str, inputs: list[str], output: str) -> bytes:
    return b"".join(_str(1, i) for i in inputs) + _str(2, output) + _str(3, output) + _str(4, op)


def save_onnx(policy: LinearPolicy, path: str | Path) -> None:
    """Write ``policy`` to ``path`` as an ONNX model (see the module's docstring)."""
    nodes = [
        _node("Sub", ["obs", "mean"], "centred"),
        _node("Div", ["centred", "std"], "scaled"),
        _node("MatMul", ["scaled", "W_T"], "raw"),
        _node("Clip", ["raw", "lo", "hi"], "action"),
    ]
    inits = [
        _tensor("mean", policy.mean.reshape(SIZE)),
        _tensor("std", policy.std.reshape(SIZE)),
        _tensor("W_T", policy.W.T),
        _tensor("lo", np.array(-1.0)),
        _tensor("hi", np.array(1.0)),
    ]
    graph = (
        b"".join(_bytes(1, n) for n in nodes)
        + _str(2, "wmr_mj_linear_policy")
        + b"".join(_bytes(5, t) for t in inits)
        + _bytes(11, _value_info("obs", ("N", SIZE)))
        + _bytes(12, _value_info("action", ("N", 2)))
    )
    meta = {"residual": policy.residual, "base_params": json.dumps(policy.base_params or {})}
    model = (
        _int(1, _IR_VERSION)
        + _str(2, "wmr_mj")
        + _bytes(7, graph)
        + _bytes(8, _str(1, "") + _int(2, _OPSET))
        + b"".join(_bytes(14, _str(1, k) + _str(2, v)) for k, v in meta.items())
    )
    Path(path).write_bytes(model)


__all__ = ["save_onnx"]
