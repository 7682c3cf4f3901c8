"""The contact-normal network f_NN of Appendix C in PyTorch, mirroring handsync-tactile's
ContactNormalNet: input normalisation (x - mean) / std, fully connected ReLU hidden layers, a
linear 3-output layer, rows normalised to unit length.

`mean` and `std` are frozen nn.Parameters (not buffers) so that TorchScript's
named_parameters() exposes them to tch (ContactNormalNet::copy_from_named)."""

import torch
from torch import nn

ELECTRODES = 19


class ContactNormalNet(nn.Module):
    def __init__(self, hidden_layers: int = 2, width: int = 200):
        super().__init__()
        self.mean = nn.Parameter(torch.zeros(ELECTRODES), requires_grad=False)
        self.std = nn.Parameter(torch.ones(ELECTRODES), requires_grad=False)
        layers = []
        fan_in = ELECTRODES
        for _ in range(hidden_layers):
            layers += [nn.Linear(fan_in, width), nn.ReLU()]
            fan_in = width
        layers.append(nn.Linear(fan_in, 3))
        self.net = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.net((x - self.mean) / self.std)
        return y / (y * y).sum(dim=1, keepdim=True).sqrt().clamp_min(1e-12)
