# Table of contents of the book (Jupyter Book 1, sphinx-external-toc).
# Every page under notebooks/ must be listed: the build runs with warnings as errors, and a
# page that no toctree includes is a warning. Captions map the notebooks to the paper's sections.
format: jb-book
root: index
parts:
  - caption: "The paper, section by section"
    chapters:
      - file: 01_cayley_rotation
        title: "§2 — The Cayley rotation (eqs. 2–3)"
      - file: 02_collinearity_and_elimination
        title: "§2–3 — Collinearity, eliminating the centre (eqs. 1, 4–7)"
      - file: 03_scale_factor_system
        title: "§3 — The scale-factor system (eqs. 8–12)"
      - file: 04_groebner_dixon
        title: "§3 — Solving eq. 12: Gröbner, Dixon, Sylvester"
      - file: 05_rotation_and_centre
        title: "§4–5 — Rotation parameters and centre (eqs. 13–16)"
      - file: 08_the_method_end_to_end
        title: "§3–5 — The method end to end (eqs. 12–16)"
  - caption: "Beyond the paper"
    chapters:
      - file: 06_code_generation
        title: "Code generation: the solver from the derivation"
      - file: 07_beyond_three_points
        title: "§6 — Beyond three points; the paper's claims"
      - file: 09_appendix_solver_engineering
        title: "Appendix: solver engineering"
  - caption: "Using the code"
    chapters:
      - file: reference
      - file: cli
      - file: limits
      - file: real_data
      - file: benchmarks
  - caption: "Reference"
    chapters:
      - file: notation
      - file: errata
      - file: references
      - file: maintaining
