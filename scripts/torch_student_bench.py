#!/usr/bin/env python3
"""PyTorch's rate for the distillation step on this machine (the reference figure of train/README.md): the student
257-512-256-128-20 with ELU, 0.5 MSE against random labels, Adam, forward + backward + step, samples/s
on 1 and 2 threads for batches of 4,096 and 10,000 (medians of 5 steps after 3 warm-ups).
Not part of the build or the tests: `pip install torch`, then `python3 scripts/torch_student_bench.py`,
and compare with `cargo run --release -p train -- bench`."""
import statistics
import time

import torch


def rate(threads: int, batch: int) -> float:
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    net = torch.nn.Sequential(
        torch.nn.Linear(257, 512), torch.nn.ELU(),
        torch.nn.Linear(512, 256), torch.nn.ELU(),
        torch.nn.Linear(256, 128), torch.nn.ELU(),
        torch.nn.Linear(128, 20),
    )
    opt = torch.optim.Adam(net.parameters(), lr=3e-4)
    x = torch.rand(batch, 257) * 2 - 1
    y = torch.rand(batch, 20) * 2 - 1
    times = []
    for k in range(8):
        t = time.perf_counter()
        opt.zero_grad(set_to_none=True)
        loss = 0.5 * ((net(x) - y) ** 2).mean()
        loss.backward()
        opt.step()
        if k >= 3:
            times.append(time.perf_counter() - t)
    return batch / statistics.median(times)


if __name__ == "__main__":
    print(f"torch {torch.__version__}, {torch.backends.cpu.get_cpu_capability()}")
    for threads in (1, 2):
        for batch in (4096, 10000):
            print(f"{threads} thread(s), batch {batch}: {rate(threads, batch):,.0f} samples/s")
