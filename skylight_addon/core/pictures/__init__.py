"""Pictures drawn from numbers: tone maps, false colour with its legend, plan-view heat maps, plots,
and the descriptive statistics printed beside them. No output folder is chosen here: the writers
of each job (``core.outputs`` for a render, ``core.compare``, ``core.annual``, ``core.ibl``) use them."""
