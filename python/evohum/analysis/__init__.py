"""The analysis layer: multi-seed studies (:mod:`.study`), the robustness report
(:mod:`.robustness`), the paper's claims (:mod:`.claims`), statistics (:mod:`.stats`),
and choosing between candidates on validation worlds (:mod:`.selection`)."""
