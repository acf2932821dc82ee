"""Plant-independent foundations: errors, schedules, settings, SE(2), the record format and atomic writes.

Nothing here imports from :mod:`fea.fem`, :mod:`fea.plants` or the top-level modules.
"""
