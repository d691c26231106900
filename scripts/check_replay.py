#!/usr/bin/python3
"""Check a curio replay snapshot (replay-<env_steps>.h5) the way D4RL users load one.

Usage: scripts/check_replay.py FILE.h5

Loads every dataset into a dict of numpy arrays (h5py visititems, as d4rl's get_dataset does),
checks the D4RL layout (docs/files.md, replay snapshots): observations (N, obs_dim),
actions (N, act_dim), rewards / terminals / timeouts (N,), terminals and timeouts numpy bool,
next_observations (N, obs_dim), infos/env_index and infos/episode_id (N,), every key with the same
N, float arrays finite, and the root attributes (format, obs_dim, act_dim, size) agreeing with
the data. Then builds a qlearning_dataset-style dict and prints a one-line JSON summary:
{"file", "n", "obs_dim", "act_dim", "terminals", "timeouts", "episodes"}.
Exits 1 with a message naming the file on the first failed check (2 on bad usage).
"""
import json
import sys

import h5py
import numpy as np


class CheckError(Exception):
    pass


def require(condition, message):
    if not condition:
        raise CheckError(message)


def load_dataset(path):
    """Every dataset in the file as a numpy array, keyed by its path ("infos/episode_id")."""
    data = {}
    with h5py.File(path, "r") as f:
        attrs = {k: f.attrs[k] for k in f.attrs}

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data[name] = obj[()] if obj.shape == () else obj[:]

        f.visititems(visit)
    return data, attrs


def attr_text(value):
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def check(path):
    data, attrs = load_dataset(path)

    required = {
        "observations": np.float32,
        "actions": np.float32,
        "rewards": np.float32,
        "terminals": np.bool_,
        "timeouts": np.bool_,
        "next_observations": np.float32,
        "infos/env_index": np.int32,
        "infos/episode_id": np.int64,
    }
    for key, dtype in required.items():
        require(key in data, f"dataset '{key}' is missing")
        require(data[key].dtype == dtype, f"dataset '{key}' has dtype {data[key].dtype}, expected {np.dtype(dtype)}")

    obs = data["observations"]
    act = data["actions"]
    require(obs.ndim == 2, f"observations has shape {obs.shape}, expected (N, obs_dim)")
    require(act.ndim == 2, f"actions has shape {act.shape}, expected (N, act_dim)")
    n, obs_dim = obs.shape
    act_dim = act.shape[1]
    # the checks d4rl's get_dataset makes
    require(data["next_observations"].shape[1:] == obs.shape[1:],
            f"next_observations has shape {data['next_observations'].shape}, observations {obs.shape}")
    for key in ("rewards", "terminals", "timeouts", "infos/env_index", "infos/episode_id"):
        require(data[key].shape == (n,), f"{key} has shape {data[key].shape}, expected ({n},)")
    # check_mujoco_datasets.py: every key has the same N
    for key, value in data.items():
        require(value.ndim >= 1 and value.shape[0] == n,
                f"dataset '{key}' has shape {value.shape}, expected {n} rows like observations")
    for key in ("observations", "actions", "rewards", "next_observations"):
        bad = np.flatnonzero(~np.isfinite(data[key]).reshape(n, -1).all(axis=1)) if n else []
        require(len(bad) == 0, f"{key} has non-finite values (first at row {bad[0] if len(bad) else 0})")

    # root attributes of a curio snapshot
    require(attr_text(attrs.get("format", "")) == "curio.replay",
            f"root attribute format is {attr_text(attrs.get('format', '(missing)'))!r}, expected 'curio.replay'")
    for name, want in (("obs_dim", obs_dim), ("act_dim", act_dim), ("size", n)):
        require(name in attrs, f"root attribute '{name}' is missing")
        require(int(attrs[name]) == want, f"root attribute {name} is {int(attrs[name])}, but the data say {want}")
    require(attr_text(attrs.get("row_order", "")) == "chronological",
            f"root attribute row_order is {attr_text(attrs.get('row_order', '(missing)'))!r}, expected 'chronological'")

    # qlearning_dataset-style dict; next_observations is stored explicitly (the true final
    # observation at episode ends), so no row is dropped the way d4rl drops timeout rows
    qlearning = {
        "observations": obs,
        "actions": act,
        "next_observations": data["next_observations"],
        "rewards": data["rewards"],
        "terminals": data["terminals"],
    }
    require(all(v.shape[0] == n for v in qlearning.values()), "qlearning_dataset arrays differ in length")

    if n:
        pairs = np.stack([data["infos/env_index"].astype(np.int64), data["infos/episode_id"]], axis=1)
        episodes = int(np.unique(pairs, axis=0).shape[0])
    else:
        episodes = 0
    return {
        "file": path,
        "n": int(n),
        "obs_dim": int(obs_dim),
        "act_dim": int(act_dim),
        "terminals": int(np.count_nonzero(data["terminals"])),
        "timeouts": int(np.count_nonzero(data["timeouts"])),
        "episodes": episodes,
    }


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        print("usage: scripts/check_replay.py FILE.h5", file=sys.stderr)
        return 2
    path = argv[1]
    try:
        summary = check(path)
    except CheckError as e:
        print(f"check_replay: {path}: {e}", file=sys.stderr)
        return 1
    except (OSError, KeyError, ValueError, TypeError) as e:
        print(f"check_replay: {path}: cannot read: {e}", file=sys.stderr)
        return 1
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
