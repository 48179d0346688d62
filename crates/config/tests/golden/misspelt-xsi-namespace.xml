<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instanse">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
</application>
