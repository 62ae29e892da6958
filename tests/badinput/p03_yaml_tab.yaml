schema_version: 1
id: bad
	title: x
