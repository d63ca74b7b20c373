Acl = A - B @ K
