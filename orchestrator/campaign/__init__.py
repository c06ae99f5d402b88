"""Campaigns: many co-simulations of one base scenario (faults x parameters x seeds), resumable.

``design`` (campaign files, the runs of a design), ``worker`` (one run in a worker process, cached
masters), ``results`` (the run log, the table, the summary and its figures), ``runner``
(:func:`run_campaign` on a local process pool or a Dask cluster).
"""

from .design import Campaign, RunSpec, load_campaign, parse_campaign
from .runner import CampaignReport, run_campaign, worker_context

__all__ = ["Campaign", "RunSpec", "CampaignReport", "load_campaign", "parse_campaign", "run_campaign",
           "worker_context"]
