"""Contact geometry: contact point search of wheel profiles on rail profiles, wheelset on track, tables, conicity inputs."""
