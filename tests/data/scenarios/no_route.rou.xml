<?xml version="1.0" encoding="UTF-8"?>
<!-- No route at all: iaplan must reject the scenario naming it. -->
<routes>
</routes>
