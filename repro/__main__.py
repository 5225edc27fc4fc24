from repro.cli import main

if __name__ == "__main__":  # a guard: spawned worker processes import this module as __mp_main__
    raise SystemExit(main())
