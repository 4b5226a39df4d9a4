"""What the certificate tests share: a malformed certificate is refused with one line naming the field."""

import copy

import pytest

from vvbench.certificates import CertificateError


def assert_refused(record_type, certificate: dict, edit, field: str):
    """``record_type.from_json`` of ``certificate`` edited by ``edit`` raises a one-line
    :class:`CertificateError` that names ``field``."""
    c = copy.deepcopy(certificate)
    edit(c)
    with pytest.raises(CertificateError) as err:
        record_type.from_json(c)
    msg = str(err.value)
    assert field in msg and "\n" not in msg, msg
