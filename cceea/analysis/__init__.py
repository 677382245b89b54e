"""Analysis of results folders: statistics (``stats``), tables (``summary``), figures (``plot``), the HTML
report (``report``) and the planner reference figures runs are compared with (``planner_reference``)."""
