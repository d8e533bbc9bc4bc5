#!/usr/bin/env python3
"""Re-saves a PyTorch checkpoint as a plain {name: tensor} dict that symfm6d reads in C++.

LibTorch's unpickler (1.13 and 2.11 alike) cannot read Python's collections.OrderedDict (what
model.state_dict() returns) or the legacy non-zip format of older .pth files, so reference
checkpoints are converted once, with the Python of the build's torch (.venv/bin/python):

    .venv/bin/python scripts/convert_checkpoint.py IN OUT [--trust]

The checkpoint is loaded with weights_only=True (tensors and plain containers only). A checkpoint
that also pickles other objects (a Lightning .ckpt's hyper-parameters, FFB6D's argparse options)
needs --trust: it is then fully unpickled, which runs code from the file, so only for files from a
source you trust.

IN may be a plain state dict, FFB6D's .pth.tar ({"model_state": ...}), a Lightning .ckpt
({"state_dict": ...}) or torchvision's resnet34-333f7ec4.pth. Prefixes such as "module." and
"model." are kept: symfm6d's LoadStateDict strips them. Non-tensor entries are dropped.
"""
import sys

import torch


def main() -> int:
    args = [a for a in sys.argv[1:] if a != "--trust"]
    trust = len(args) != len(sys.argv) - 1
    if len(args) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    source, target = args
    try:
        loaded = torch.load(source, map_location="cpu", weights_only=not trust)
    except Exception as error:  # noqa: BLE001 - report any unreadable file the same way
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        hint = "" if trust else " (if it pickles more than tensors and you trust it: --trust)"
        print(f"error: {source}: cannot load ({reason}){hint}", file=sys.stderr)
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
