"""Figures: the house style, yards, plans, tracking reports and GIFs, the paper, studies."""
