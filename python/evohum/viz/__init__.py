"""What a person looks at: the paper's figures and the filmstrip (:mod:`.plots`), the
offline 3D replay page (:mod:`.viewer`) and videos (:mod:`.video`)."""
