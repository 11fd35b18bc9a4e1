#!/usr/bin/env python3
"""Checks an ONNX policy written by `trainer export --onnx` with onnxruntime, an independent
runtime: the ONNX checker passes, the graph has the documented input and outputs, and on the
given raw observations its outputs match the expected ones (the project's own plain-Rust
forward pass) within |diff| <= TOL * max(1, |expected|) (default TOL 1e-5).

Usage: check-onnx.py MODEL.onnx OBS.f32 ACTION.f32 [VALUE.f32] [--tol TOL]
  OBS.f32: float32 little-endian, batch x obs_dim; ACTION.f32 batch x act_dim; VALUE.f32 batch.
Prints one JSON line: {"ok": ..., "max_action_err": ..., "max_value_err": ..., ...}.
(scripts/setup-onnx.sh installs onnxruntime and onnx into .venv.)
"""
import json
import sys

import numpy as np
import onnx
import onnxruntime as ort


def main():
    args = sys.argv[1:]
    tol_rel = 1e-5
    if "--tol" in args:
        k = args.index("--tol")
        tol_rel = float(args[k + 1])
        del args[k:k + 2]
    model_path, obs_path, act_path = args[:3]
    value_path = args[3] if len(args) > 3 else None
    model = onnx.load(model_path)
    onnx.checker.check_model(model, full_check=True)
    session = ort.InferenceSession(model_path, providers=["CPUExecutionProvider"])
    inputs = session.get_inputs()
    outputs = [o.name for o in session.get_outputs()]
    obs_dim = inputs[0].shape[1]
    obs = np.fromfile(obs_path, dtype="<f4").reshape(-1, obs_dim)
    expected = np.fromfile(act_path, dtype="<f4").reshape(obs.shape[0], -1)
    got = session.run(None, {inputs[0].name: obs})
    tol = lambda want: tol_rel * np.maximum(1.0, np.abs(want))
    rel = lambda err, want: float((err / np.maximum(1.0, np.abs(want))).max())
    err = np.abs(got[0] - expected)
    report = {
        "input": inputs[0].name,
        "input_shape": [str(d) for d in inputs[0].shape],
        "outputs": outputs,
        "opset": model.opset_import[0].version,
        "batch": int(obs.shape[0]),
        "tol": tol_rel,
        "max_action_err": float(err.max()),
        "max_action_rel": rel(err, expected),
        "action_ok": bool((err <= tol(expected)).all()),
    }
    ok = report["action_ok"] and report["input"] == "observation" and outputs[0] == "action"
    if value_path:
        want = np.fromfile(value_path, dtype="<f4").reshape(-1, 1)
        verr = np.abs(got[1] - want)
        report["max_value_err"] = float(verr.max())
        report["max_value_rel"] = rel(verr, want)
        report["value_ok"] = bool((verr <= tol(want)).all())
        ok = ok and report["value_ok"] and outputs[1] == "value"
    report["ok"] = bool(ok)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
