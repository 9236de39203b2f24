"""Jobs on scenarios: plan then track, the open-loop check, studies over many cases."""
