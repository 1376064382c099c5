"""The closed-loop model and its data: what is constant about a mechanism, and every buffer.

See :mod:`parallel_adaptive.model.closed_loop`.
"""
