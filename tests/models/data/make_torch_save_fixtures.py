"""Writes the small torch.save files read by models_test.cc (StateDict.ReadsPythonTorchSave).

Run with any Python torch (checked with Debian's python3-torch 1.13):
    python3 make_torch_save_fixtures.py
Not needed to build or run the tests; the outputs are checked in.

LibTorch's unpickler cannot rebuild a collections.OrderedDict (what model.state_dict()
returns): it reads it as None. Checkpoints must hold plain dicts, torch.save(dict(sd), path);
ordered_dict_state.pt checks that symfm6d says so.
"""
import collections

import torch

weight = torch.arange(6, dtype=torch.float32).reshape(2, 3) / 10.0
bias = torch.tensor([0.5, -0.5])
state = collections.OrderedDict([("module.a.weight", weight), ("module.a.bias", bias)])
torch.save({"epoch": 3, "model_state": dict(state)}, "ffb6d_style_checkpoint.pt")
torch.save({k.replace("module.", "model."): v for k, v in state.items()}, "plain_state_dict.pt")
torch.save(state, "ordered_dict_state.pt")
