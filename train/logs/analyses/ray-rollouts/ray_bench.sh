#!/bin/bash
P=target/pyvenv/bin/python; S=python/examples/ray_rollouts.py
for rep in 1 2 3; do
  for cfg in "--in-process --envs 64" "--actors 1 --envs 64" "--actors 2 --envs 32" "--actors 2 --envs 64"; do
    echo "rep $rep: $cfg"
    $P $S $cfg --steps 100 --iterations 8 2>&1 | grep -E "collection"
  done
done
