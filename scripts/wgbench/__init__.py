"""Benchmark the WormGear FMUs against their peers and against the arithmetic floor.

Builds the FMUs from scratch, then measures, each figure a median over repeated runs and
each comparison a ratio taken in the same run:
  - per-step cost from C (fmu/bench/bench_fmu.c): set inputs, fmi2DoStep, get outputs;
    one Model Exchange evaluation (fmi2GetDerivatives); the physics floor
    (fmu/bench/bench_floor.c: the model and physics alone, no FMI layer, no integrator)
  - per-step cost through fmpy's FMU2Slave
  - a worm-drive and a Torsen scenario run by the FMU from C, by fmpy (CS and ME), by
    rumoca on the Modelica twin and by the numpy oracle: wall time, ratio, accuracy
  - build time and FMU sizes; a sweep of N scenarios on 1 and 2 threads
  - the step-time distribution of every FMU in each friction regime (fmu/bench/bench_latency.c)
  - work-precision against the FMUs omc exports (fmu/bench/bench_precision.c, fmpy for ME)
and writes one Markdown table (default docs/benchmark.md) with the machine it ran on, a
work-precision plot (docs/work-precision.png) and, on request, the figures as JSON.

One module per kind of measurement (machine, build, cstep, fmpystep, scenarios, stiff,
sweep, profile, latency, workprecision), the targets, one report writer (report) and the
command line (cli); scripts/bench.py is its entry point.

Examples:
  python scripts/bench.py                       # full sizes, a few minutes
  python scripts/bench.py --quick               # tiny sizes, seconds (a smoke test)
  python scripts/bench.py --out /tmp/b.md --json /tmp/b.json --keep
"""
