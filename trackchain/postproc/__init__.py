"""Post-processing of saved runs (joint reactions, modal forces, stresses); free of Exudyn."""
