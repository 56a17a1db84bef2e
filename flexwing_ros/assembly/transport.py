"""From a config's ``run:`` section to the transports' settings."""

from __future__ import annotations

from typing import Any

from flexwing_ros.config import Config


def dds_settings(cfg: Config) -> Any:
    """The :class:`flexwing_ros.transport.dds.DdsSettings` of ``cfg.run.dds`` (domain, peers,
    interface, node timeout, containers) with the run's BLAS threads per node process."""
    from flexwing_ros.transport.dds import DdsSettings

    d = cfg.run.dds
    return DdsSettings(domain_id=d.domain_id, peers=tuple(d.peers), interface=d.interface,
                       node_timeout=d.node_timeout, blas_threads=cfg.run.blas_threads,
                       containers=tuple(tuple(g) for g in d.containers))


__all__ = ["dds_settings"]
