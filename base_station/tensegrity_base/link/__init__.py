"""UDP link to the struts: discovery, health, heartbeats, command retries (see link.link)."""
