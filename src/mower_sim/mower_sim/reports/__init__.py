"""Tables, figures and JSON: of scenario results (``scenario_report``), of a run from its bag
(``report_bag``, ``mower-report``), of what the launcher observed (``run_metrics``), the
paper's values (``paper_values``) and the output files' checks (``outputs``).
"""
