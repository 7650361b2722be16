"""The reconstruction filters: the registry (what each filter needs from the host) and sampling."""
from .registry import FILTERS, PAPER_FILTERS, Filter, get_filter

__all__ = ["FILTERS", "PAPER_FILTERS", "Filter", "get_filter"]
