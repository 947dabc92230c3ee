<?xml version="1.0" encoding="UTF-8"?>
<!-- iaplan inserts its own vehicles; only the route is needed. -->
<routes>
    <route id="main" edges="approach main"/>
</routes>
