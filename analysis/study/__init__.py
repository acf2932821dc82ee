"""Studies of the whole loop: the model-based loop and black-box peers, charged for every simulated cycle.

``bench`` holds one setting (a resolved run, its output folder and the shared cache); ``evaluator``
scores a cycle by the workflow's periodic verification; ``peers`` are the black-box optimisers;
``loop`` runs the workflow itself (Snakemake) on a budget and reads its cost from its results layout;
``traces`` runs one method with one seed, resumably, and summarises the traces.
"""
