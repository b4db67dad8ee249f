"""granwall.report: the analysis presented: tables written, figures, report.md/.html."""
