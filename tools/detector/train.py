"""Train the learned detector on sim-rendered range images and export it as ONNX (numpy only; `onnx` to write).

The network: four circular 1-D convolutions over the 72 sectors (kernel 5, dilations 1, 2, 4, then a 1x1;
16 channels, ReLU), receptive field 29 sectors. Per sector it gives a centre logit and the obstacle's radius,
its centre's distance beyond the measured range and its bearing offset (CenterNet-style); loss: weighted binary cross-entropy on the centre
logits, squared error of the three at the labelled sectors. Adam, full numpy backpropagation.

    python -m fcuemu.tools.detector.train --samples 12000 --epochs 20 --out model.onnx
    python -m fcuemu.tools.detector.build ...   # the same, then its accuracy measured and recorded
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from .data import N, SENSOR, generate

LAYERS = ((2, 16, 5, 1), (16, 16, 5, 2), (16, 16, 5, 4), (16, 4, 1, 1))  # in, out, kernel, dilation
SCALE = np.array([2.0, 2.0, 1.0], np.float32)  # radius, centre beyond the range, offset: the regression's units
POS_WEIGHT = 20.0


def init(rng):
    params = []
    for cin, cout, k, _ in LAYERS:
        params.append([rng.normal(0, np.sqrt(2.0 / (cin * k)), (cout, cin, k)).astype(np.float32),
                       np.zeros(cout, np.float32)])
    params[-1][1][0] = -3.0  # centres are rare: start the logits low
    return params


def _gather(x, k, dil):
    return np.stack([np.roll(x, -(j - k // 2) * dil, axis=2) for j in range(k)], axis=2)  # (B, C, K, N)


def forward(params, x, keep=False):
    cache = []
    h = x
    for li, ((w, b), (_, _, k, dil)) in enumerate(zip(params, LAYERS)):
        g = _gather(h, k, dil)
        z = np.einsum("ock,bckn->bon", w, g, optimize=True) + b[None, :, None]
        if keep:
            cache.append((g, z))
        h = np.maximum(z, 0.0) if li < len(LAYERS) - 1 else z
    return (h, cache) if keep else h


def loss_and_grads(params, x, heat, reg):
    out, cache = forward(params, x, keep=True)
    logit = out[:, 0]
    p = 1.0 / (1.0 + np.exp(-logit))
    wts = np.where(heat > 0, POS_WEIGHT, 1.0)
    bce = -(wts * (heat * np.log(p + 1e-7) + (1 - heat) * np.log(1 - p + 1e-7))).mean()
    mask = heat[:, None, :]
    target = reg / SCALE[None, :, None]
    err = (out[:, 1:] - target) * mask
    npos = max(1.0, float(mask.sum()))
    mse = (err * err).sum() / npos
    dout = np.zeros_like(out)
    dout[:, 0] = wts * (p - heat) / heat.size
    dout[:, 1:] = 2.0 * err / npos
    grads = [None] * len(params)
    d = dout
    for li in reversed(range(len(params))):
        w, _ = params[li]
        g, z = cache[li]
        if li < len(params) - 1:
            d = d * (z > 0)
        dw = np.einsum("bon,bckn->ock", d, g, optimize=True)
        db = d.sum(axis=(0, 2))
        grads[li] = (dw, db)
        if li:
            dg = np.einsum("ock,bon->bckn", w, d, optimize=True)
            _, _, k, dil = LAYERS[li]
            d = sum(np.roll(dg[:, :, j, :], (j - k // 2) * dil, axis=2) for j in range(k))
    return bce + mse, grads


def train(X, H, R, epochs: int, seed: int, batch: int = 256, lr: float = 3e-3, log=print):
    rng = np.random.default_rng(seed)
    params = init(rng)
    m = [[np.zeros_like(a) for a in layer] for layer in params]
    v = [[np.zeros_like(a) for a in layer] for layer in params]
    t = 0
    for epoch in range(epochs):
        order = rng.permutation(len(X))
        total = 0.0
        for s in range(0, len(X), batch):
            idx = order[s:s + batch]
            shift = int(rng.integers(0, N))  # the ring turned: the same scene from another heading
            xb, hb, rb = (np.roll(a[idx], shift, axis=-1) for a in (X, H, R))
            loss, grads = loss_and_grads(params, xb, hb, rb)
            total += loss * len(idx)
            t += 1
            rate = lr * (0.5 * (1 + np.cos(np.pi * epoch / epochs)))
            for li, (dw, db) in enumerate(grads):
                for j, gr in enumerate((dw, db)):
                    m[li][j] = 0.9 * m[li][j] + 0.1 * gr
                    v[li][j] = 0.999 * v[li][j] + 0.001 * gr * gr
                    mh, vh = m[li][j] / (1 - 0.9 ** t), v[li][j] / (1 - 0.999 ** t)
                    params[li][j] -= rate * mh / (np.sqrt(vh) + 1e-8)
        log(f"epoch {epoch + 1}/{epochs}: loss {total / len(X):.4f}")
    return params


def export_onnx(params, path: str) -> None:
    """The network as an ONNX graph: input `ranges` (1, 2, 72) -> output `heads` (1, 4, 72); circular padding as
    slices concatenated around each convolution."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    nodes, inits = [], []
    h = "ranges"
    for li, ((w, b), (_, _, k, dil)) in enumerate(zip(params, LAYERS)):
        pad = (k // 2) * dil
        src = h
        if pad:
            for name, vals in ((f"s{li}_a", [N - pad]), (f"e{li}_a", [N]), (f"s{li}_b", [0]), (f"e{li}_b", [pad]),
                               (f"ax{li}", [2])):
                inits.append(numpy_helper.from_array(np.array(vals, np.int64), name))
            nodes.append(helper.make_node("Slice", [h, f"s{li}_a", f"e{li}_a", f"ax{li}"], [f"tail{li}"]))
            nodes.append(helper.make_node("Slice", [h, f"s{li}_b", f"e{li}_b", f"ax{li}"], [f"head{li}"]))
            nodes.append(helper.make_node("Concat", [f"tail{li}", h, f"head{li}"], [f"pad{li}"], axis=2))
            src = f"pad{li}"
        inits += [numpy_helper.from_array(w.astype(np.float32), f"w{li}"),
                  numpy_helper.from_array(b.astype(np.float32), f"b{li}")]
        out = "heads" if li == len(params) - 1 else f"z{li}"
        nodes.append(helper.make_node("Conv", [src, f"w{li}", f"b{li}"], [out], dilations=[dil], kernel_shape=[k],
                                      pads=[0, 0]))
        if li < len(params) - 1:
            nodes.append(helper.make_node("Relu", [out], [f"h{li}"]))
            h = f"h{li}"
    graph = helper.make_graph(nodes, "range_detector", [helper.make_tensor_value_info("ranges", TensorProto.FLOAT,
                                                                                        [1, 2, N])],
                              [helper.make_tensor_value_info("heads", TensorProto.FLOAT, [1, 4, N])], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)], producer_name="fcuemu")
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m fcuemu.tools.detector.train", description=__doc__.split("\n")[0])
    p.add_argument("--samples", type=int, default=20000)
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", required=True, help="the .onnx file")
    a = p.parse_args(argv)
    train_and_export(a.samples, a.epochs, a.seed, a.out)
    return 0


def train_and_export(samples: int, epochs: int, seed: int, out: str) -> None:
    t0 = time.monotonic()
    X, H, R, _ = generate(samples, seed)
    print(f"{samples} training images ({int(H.sum())} obstacles) in {time.monotonic() - t0:.0f} s", flush=True)
    params = train(X, H, R, epochs, seed, log=lambda s: print(s, flush=True))
    export_onnx(params, out)


if __name__ == "__main__":
    raise SystemExit(main())
