"""Figures of results: the figure schema (no matplotlib) and the drawing (matplotlib, Agg).

``schema`` (:class:`FigureSpec` and the keys a figure and a panel take), ``plotting`` (checking a
figure against matplotlib, drawing one run or several overlaid, writing the files).
"""
