#!/usr/bin/env python3
"""Re-saves a PyTorch checkpoint as a plain {name: tensor} dict that symfm6d reads in C++.

LibTorch 1.13's unpickler turns Python's collections.OrderedDict (what model.state_dict()
returns) into None and cannot read the legacy non-zip format of older .pth files, so reference
checkpoints are converted once, with Debian's python3-torch:

    python3 scripts/convert_checkpoint.py IN OUT

IN may be a plain state dict, FFB6D's .pth.tar ({"model_state": ...}), a Lightning .ckpt
({"state_dict": ...}) or torchvision's resnet34-333f7ec4.pth. Prefixes such as "module." and
"model." are kept: symfm6d's LoadStateDict strips them. Non-tensor entries are dropped.
"""
import sys

import torch


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    source, target = sys.argv[1], sys.argv[2]
    try:
        loaded = torch.load(source, map_location="cpu")
    except Exception as error:  # noqa: BLE001 - report any unreadable file the same way
        print(f"error: {source}: cannot load ({error})", file=sys.stderr)
        return 1
    state = loaded
    if isinstance(loaded, dict):
        for key in ("model_state", "state_dict"):
            if key in loaded and isinstance(loaded[key], dict):
                state = loaded[key]
                break
    if not isinstance(state, dict):
        print(f"error: {source}: no state dict inside (a {type(state).__name__})", file=sys.stderr)
        return 1
    plain = {str(k): v.detach().cpu().contiguous() for k, v in state.items() if torch.is_tensor(v)}
    if not plain:
        print(f"error: {source}: the state dict holds no tensors", file=sys.stderr)
        return 1
    torch.save(plain, target)
    print(f"wrote {target}: {len(plain)} tensors")
    return 0


if __name__ == "__main__":
    sys.exit(main())
