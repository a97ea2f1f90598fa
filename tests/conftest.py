"""The ROS domain of the test session, leased (raps_bringup.dds.domain_lease) for the whole session.

The root conftest.py picks the session's ROS_DOMAIN_ID; here it is leased, so no other run or test
session on this machine uses it meanwhile (another ID is leased when it is taken), and handed down
to the children (`raps run`, nodes) through an inherited descriptor: a `raps run` on the session's
domain shares the session's lease instead of being refused. Each parallel worker of scripts/test
(pytest-xdist) is a session of its own, on a domain of its own (ROS_DOMAIN_ID when it is free, else
the lowest free one). A worker's graph tests run one after the other on it; a test that needs
a domain of its own leases one (``--domain-id auto``).
"""
from __future__ import annotations

import os

from raps_bringup.dds import domain_lease


def _lease_session_domain() -> domain_lease.DomainLease:
    try:
        return domain_lease.lease(None, "pytest session")
    except (domain_lease.DomainInUseError, ValueError):
        return domain_lease.lease(-1, "pytest session")


SESSION_LEASE = _lease_session_domain()
os.environ.update(domain_lease.share_with_children(SESSION_LEASE))
