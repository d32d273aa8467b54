"""Watching and keeping runs: the MCAP recording (`record`), the live view server (`live_server`,
`live_state`, `static/`), the console progress lines (`progress`), reading MCAP back (`mcap_read`)
and the aggregate tables and plots of many run folders (`table`, `aggregate_plot`).

Everything here is an observer of a run's `daemon.runlog.RunLog` (its `record`, `saved`, `frame`
and `close` calls) or reads finished run folders; nothing here drives the robot. Modules are
imported only by the commands that use them (`run`, `table`), so `tensegrity-base --help` stays fast.
"""
