"""Uncertain inputs: their samples (:mod:`.sampling`), each design run on
every sample as one batch with its statistics reduced as the batch goes
(:mod:`.batch`, :mod:`.stats`), the global sensitivity (:mod:`.sensitivity`)
and one design's risk (:mod:`.risk`)."""
