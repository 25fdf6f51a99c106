"""The robustness campaign: units from the spread × temperatures, each through the battery.

``spec`` — what to run (:class:`CampaignSpec`, its pairs); ``pair`` — one unit at one
temperature: dead-zone estimates, then the whole battery (a top-level function, so it
pickles for a process pool or a Dask worker); ``summary`` — pass rates per item and per
group, the worst cases; ``runner`` — the executors (local process pool, Dask) and the
progress bar.
"""

from app.campaign.pair import DEAD_ZONE_SOURCES, PairTask, run_pair
from app.campaign.runner import CampaignResult, run_campaign
from app.campaign.spec import CampaignSpec
from app.campaign.summary import summarise

__all__ = [
    "DEAD_ZONE_SOURCES",
    "CampaignResult",
    "CampaignSpec",
    "PairTask",
    "run_campaign",
    "run_pair",
    "summarise",
]
