<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="33" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="Entity" id="vision" positionId="vision" />
</application>
